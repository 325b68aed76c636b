"""Imported by every worker process of a campaign's local cluster when it
starts (a Dask preload): a Ctrl-C on the terminal reaches the whole process
group, and it is the client's to handle (it stops the campaign and closes the
cluster), so the workers ignore SIGINT instead of printing tracebacks."""
import signal
import threading

if threading.current_thread() is threading.main_thread():
    signal.signal(signal.SIGINT, signal.SIG_IGN)
