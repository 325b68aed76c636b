"""Property-based test of the command line (hypothesis): every subcommand
driven with generated arguments (valid values, boundaries, wrong types, NaN,
infinities, negative and huge numbers, unknown names and options, global
options before or after the subcommand).  For every call:

* the exit status is 0 or 2 (2 only with one ``error:`` line and an empty
  stdout);
* no traceback and no CasADi text (``Traceback``, ``casadi``, ``CasADi``,
  ``Error in Function``, ``SX``, ``MX``) in stdout or stderr;
* with ``--json`` and exit 0, stdout is strict JSON (no NaN, no Infinity);
* the call takes at most 60 s (the run's phases have a 15 s budget).

Budget: four times the profile's examples per subcommand: 24 in the
``default`` profile (tests/conftest.py), deterministic, under a minute;
``--hypothesis-profile=long`` runs 600 per subcommand with fresh seeds.
``generate``, ``fmu`` and ``report`` use small models only.  The CLI runs
in this process (tests/app/cli_support.py), with the file descriptors
captured too.  ``FLEXGEN_PROPERTY_TRACE=1 pytest -s`` prints every
generated command line with its exit status.
"""
import functools
import os
import sys

import generator
from hypothesis import HealthCheck, event, given, settings, strategies as st

from cli_support import assert_bad_input, assert_clean, run, strict_json

#: Per-phase budget of every call (seconds) and the most a call may take.
BUDGET, LIMIT = 15, 60
SMALL = ["rigid_body", "gyrostat", "double_pendulum"]
MODELS = SMALL + ["samin_flap", "seltzer1973", "spinning_beam", "dual_spin", "hub_hinged_panels"]
UNKNOWN = ["rigid_bodyy", "", "-", "models.rigid_body", "../rigid_body", "gyro stat"]
PARAMS = ["I1", "I2", "I3", "Is", "Omega", "Omega_p", "m1", "l2", "kt", "L", "EI_flap", "cb", "nope", ""]
STATES = ["body_w1", "body_w3", "platform_w1", "link1_angle", "body_q0", "beam_y1", "nope"]
OPTIONS = ["attitude=quaternion", "attitude=313", "attitude=", "modes=2", "modes=0", "modes=1000",
           "modes=True", "modes=2.5", "form=angle", "frame=mean", "nope=1", "=", "modes"]

#: Numbers as the command line gets them: valid, boundary and bad.
NUMBERS = st.one_of(
    st.floats(min_value=1e-3, max_value=30.0, allow_nan=False).map(repr),
    st.sampled_from(["0", "-0", "-1", "-1e3", "1e-300", "1e300", "1e400", "nan", "NaN", "inf", "-inf",
                     "abc", "", "1e", "0x10", "True", "1,5", " 2 "]),
    st.integers(-5, 100).map(str),
)
SMALL_NUMBERS = st.one_of(st.floats(min_value=-0.1, max_value=0.1, allow_nan=False).map(repr), NUMBERS)


def pairs(flag, names, values=NUMBERS, most=3):
    """0..most repetitions of ``flag NAME=VALUE`` (sometimes without the '=')."""
    one = st.tuples(st.sampled_from(names), values, st.sampled_from([True] * 6 + [False])).map(
        lambda t: [flag, f"{t[0]}={t[1]}" if t[2] or not t[0] else t[0]])
    return st.lists(one, max_size=most).map(lambda xs: [a for x in xs for a in x])


@functools.lru_cache(maxsize=None)
def _names(model, kind):
    """The model's own parameter / state / input names (empty for an unknown model)."""
    if model not in generator.model_names():
        return ()
    m = generator.load(model)
    return tuple({"params": m.param_names, "states": m.state_names, "inputs": m.input_names}[kind])


def names(model, kind, extra):
    """Mostly the model's own names of ``kind``, sometimes one of ``extra`` (unknown, empty)."""
    own = list(_names(model, kind))
    return own * 4 + list(extra) if own else list(extra)


def options(names=OPTIONS, most=2):
    """0..most ``--option NAME=VALUE`` (the strings of :data:`OPTIONS`, some malformed)."""
    return st.lists(st.sampled_from(names), max_size=most).map(lambda xs: [a for x in xs for a in ("--option", x)])


def optional(flag, values):
    return st.one_of(st.just([]), values.map(lambda v: [flag, v]))


@st.composite
def with_globals(draw, argv):
    """``argv`` with the budget and maybe --quiet placed before or after the subcommand."""
    glob = ["--budget", str(BUDGET)] + (["--quiet"] if draw(st.booleans()) else [])
    junk = draw(st.sampled_from([[]] * 8 + [["--bogus"], ["--budget", "nan"]]))
    return glob + argv + junk if draw(st.booleans()) else argv[:1] + glob + argv[1:] + junk


def check(argv):
    """Run one generated command line and assert the properties."""
    status, out, err, seconds = run(*argv)
    event(f"exit {status}")
    if os.environ.get("FLEXGEN_PROPERTY_TRACE"):           # to see what the strategies generate
        print(status, f"{seconds:.1f}s", argv, err.strip()[:160], file=sys.__stderr__)
    assert_clean(status, out, err)
    assert seconds <= LIMIT, (argv, seconds)
    if status == 2:
        assert_bad_input(status, out, err)
    elif "--json" in argv and "--csv" not in argv:
        target = argv[argv.index("-o") + 1] if "-o" in argv else None
        strict_json(open(target).read() if target else out)     # -o FILE: the JSON is in the file
    return status


def model(names=MODELS):
    """A model name: mostly real ones, sometimes unknown or malformed."""
    return st.sampled_from(list(names) * 4 + UNKNOWN[:2]) if len(names) < 3 else \
        st.sampled_from(list(names) * 2 + UNKNOWN)


#: Four times the profile's examples per subcommand (24 in the default profile).
SETTINGS = settings(max_examples=4 * settings().max_examples,
                    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                           HealthCheck.function_scoped_fixture])


@SETTINGS
@given(st.data())
def test_list_and_describe(data):
    argv = data.draw(st.one_of(
        st.just(["list"]),
        st.tuples(model(), options()).map(lambda t: ["describe", t[0]] + t[1])))
    check(data.draw(with_globals(argv)))


@SETTINGS
@given(st.data())
def test_linearize(data):
    name = data.draw(model())
    argv = ["linearize", name]
    argv += data.draw(pairs("--set", names(name, "params", PARAMS), most=2))
    argv += data.draw(optional("--at", st.one_of(NUMBERS.map(lambda v: f"t={v}"), st.sampled_from(["x=1", "t"]))))
    argv += data.draw(st.sampled_from([[], ["--json"], ["--json", "--compact"], ["--compact"]]))
    argv += data.draw(options(OPTIONS[:4], most=1))
    check(data.draw(with_globals(argv)))


@SETTINGS
@given(st.data())
def test_simulate(tmp_path_factory, data):
    name = data.draw(model(SMALL + ["samin_flap", "spinning_beam"]))
    argv = ["simulate", name]
    time = st.one_of(st.floats(min_value=0.05, max_value=30.0, allow_nan=False).map(repr), NUMBERS)
    argv += ["--t-end", data.draw(time), "--dt", data.draw(time)]
    argv += data.draw(pairs("--init", names(name, "states", STATES), SMALL_NUMBERS, most=2))
    argv += data.draw(pairs("--input", names(name, "inputs", ["L9"]), SMALL_NUMBERS, most=1))
    argv += data.draw(pairs("--set", names(name, "params", PARAMS), most=1))
    argv += data.draw(st.sampled_from([[]] * 3 + [["--method", "bdf"], ["--method", "adams"], ["--method", "rk4"]]))
    argv += data.draw(st.sampled_from([[]] * 2 + [["--json"], ["--json"], ["--csv"], ["--json", "--csv"]]))
    out = tmp_path_factory.mktemp("sim")
    argv += data.draw(st.sampled_from([[]] * 3 + [["-o", str(out / "x.csv")], ["-o", str(out)], ["-o", "/proc/x/y"]]))
    check(data.draw(with_globals(argv)))


@SETTINGS
@given(st.data())
def test_stability(data):
    name = data.draw(model(MODELS + ["cantilever_plate", "hybrid_beam"]))
    argv = ["stability", name]
    argv += data.draw(pairs("--set", names(name, "params", PARAMS), most=2))
    argv += data.draw(optional("--critical", st.tuples(st.sampled_from(["kt", "I3", "nope"]), NUMBERS, NUMBERS).map(
        lambda t: f"{t[0]}={t[1]}:{t[2]}")))
    argv += data.draw(st.sampled_from([[], ["--json"]]))
    check(data.draw(with_globals(argv)))


@SETTINGS
@given(st.data())
def test_sweep(tmp_path_factory, data):
    out = tmp_path_factory.mktemp("sweep")
    name = data.draw(model(["rigid_body", "dual_spin"]))
    good = st.floats(min_value=0.5, max_value=500.0, allow_nan=False).map(repr)
    value = st.one_of(good, good, NUMBERS)
    count = st.one_of(st.integers(1, 3).map(str), st.integers(1, 3).map(str),
                      st.sampled_from(["0", "-2", "1e9", "x", "2.5"]))
    axis = st.tuples(st.sampled_from(names(name, "params", ["nope"])), value, value, count,
                     st.sampled_from(["", "", ":log", ":lin", ":cubic"])).map(
        lambda t: ["--vary", f"{t[0]}={t[1]}:{t[2]}:{t[3]}{t[4]}"])
    axes = st.one_of(st.lists(axis, min_size=1, max_size=2), st.lists(axis, min_size=1, max_size=1), st.just([]))
    argv = ["sweep", name] + [a for ax in data.draw(axes) for a in ax]
    argv += data.draw(pairs("--set", names(name, "params", PARAMS), most=1))
    argv += data.draw(optional("--steps", st.sampled_from(["1", "4", "0", "-3", "x", "100000"])))
    argv += data.draw(st.sampled_from([["-o", str(out / "s.csv")]] * 4 + [["-o", str(out)], []]))
    argv += data.draw(st.sampled_from([[], ["--x", "max_real"], ["--x", "nope"]]))
    check(data.draw(with_globals(argv)))


@SETTINGS
@given(st.data())
def test_report(tmp_path_factory, data):
    out = tmp_path_factory.mktemp("report")
    name = data.draw(model(["rigid_body", "double_pendulum"]))
    argv = ["report", name, "-o", str(out / "r")]
    argv += data.draw(optional("--t-end", NUMBERS))
    argv += data.draw(optional("--kick", SMALL_NUMBERS))
    argv += data.draw(pairs("--set", names(name, "params", PARAMS), most=1))
    if check(data.draw(with_globals(argv))) == 0:
        assert (out / "r" / "index.html").stat().st_size > 0


@SETTINGS
@given(st.data())
def test_generate(tmp_path_factory, data):
    out = tmp_path_factory.mktemp("gen")
    argv = ["generate"] + data.draw(st.lists(model(["rigid_body", "double_pendulum"]), min_size=1, max_size=2))
    argv += data.draw(options(["attitude=quaternion", "attitude=bad", "modes=3"], most=1))
    argv += data.draw(st.sampled_from([[], ["--jacobian", "sparse"], ["--jacobian", "csr"]]))
    argv += ["-o", str(out)]
    if check(data.draw(with_globals(argv))) == 0:
        assert not [n for n in os.listdir(out) if n.startswith((".tmp-", ".old-"))]


@SETTINGS
@given(st.data())
def test_fmu(tmp_path_factory, data):
    out = tmp_path_factory.mktemp("fmu")
    name = data.draw(model(["rigid_body"]))
    argv = ["fmu", name, "-o", str(out / "m.fmu")]
    argv += data.draw(optional("--cs-max-step", NUMBERS))
    argv += data.draw(pairs("--set", names(name, "params", PARAMS), most=1))
    check(data.draw(with_globals(argv)))
