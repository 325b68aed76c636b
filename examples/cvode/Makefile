# Build examples/cvode against a generated variant and SUNDIALS 6 (CVODE).
#
#   make MODEL_DIR=../../generated/gyrostat          -> build/cvode_gyrostat
#   make run MODEL_DIR=... ARGS="jac=krylov t_end=5"
#
# SUNDIALS: the Debian/Ubuntu package libsundials-dev (headers in
# /usr/include, libraries on the default path); elsewhere set
# SUNDIALS_INC and SUNDIALS_LIB.  CVODE's library includes the serial
# N_Vector, the dense SUNMatrix and the dense and SPGMR linear solvers.
MODEL_DIR ?= ../../generated/gyrostat
VARIANT   ?= $(notdir $(abspath $(MODEL_DIR)))
UPPER     := $(shell echo $(VARIANT) | tr '[:lower:]' '[:upper:]')
CC        ?= cc
CFLAGS    ?= -std=c99 -O2 -Wall -Wextra -pedantic
MODEL_CFLAGS ?= -std=c99 -O1 -Wall -Wextra -pedantic
SUNDIALS_INC ?=
SUNDIALS_LIB ?=
LDLIBS    ?= -lsundials_cvode -lsundials_nvecserial -lm
ARGS      ?=

MODEL_SRC := $(MODEL_DIR)/$(VARIANT).c $(wildcard $(MODEL_DIR)/$(VARIANT)_casadi*.c)
EXE       := build/cvode_$(VARIANT)

.PHONY: all run clean
all: $(EXE)

run: $(EXE)
	@./$(EXE) $(ARGS)

$(EXE): cvode_flexgen.c $(MODEL_SRC) $(MODEL_DIR)/$(VARIANT).h
	@mkdir -p build/$(VARIANT)
	for s in $(MODEL_SRC); do \
	  $(CC) $(MODEL_CFLAGS) -I$(MODEL_DIR) -c -o build/$(VARIANT)/$$(basename $$s .c).o $$s || exit 1; \
	done
	$(CC) $(CFLAGS) -DVARIANT=$(VARIANT) -DVARIANT_UPPER=$(UPPER) \
	  '-DVARIANT_HEADER="$(VARIANT).h"' -I$(MODEL_DIR) $(if $(SUNDIALS_INC),-I$(SUNDIALS_INC)) \
	  -o $@ cvode_flexgen.c build/$(VARIANT)/*.o $(if $(SUNDIALS_LIB),-L$(SUNDIALS_LIB)) $(LDLIBS)

clean:
	rm -rf build
