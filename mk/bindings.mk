# Fortran and Python bindings, tested against the staged install.
# Included by the Makefile; appends its tests to EXTRA_CHECKS (make check).
#
#   make test-fortran   generate the bind(C) module from granula.h, build the
#                       Fortran test and example with gfortran through
#                       pkg-config, run them
#   make test-python    run the ctypes binding's test with Debian's python3
#   make test-cxx-raii  run the C++ RAII example (built by test-examples)

# Debian's interpreter explicitly: a pyenv python3 on PATH may lack numpy/vtk.
PYTHON3  ?= /usr/bin/python3
GFORTRAN ?= gfortran
FFLAGS_GR ?= -std=f2018 -O2 -g -Wall -Wextra -pedantic -fimplicit-none -fcheck=all
FDIR := $(B)/bindings/fortran
FSTAGE = PKG_CONFIG_PATH=$(CURDIR)/$(B)/stage/lib/pkgconfig pkg-config

.PHONY: test-fortran test-python test-cxx-raii fortran-module

# The generated module is a build product (never committed).
$(FDIR)/granula_c.f90: granula.h bindings/fortran/gen_f03.py
	@mkdir -p $(FDIR)
	$(PYTHON3) bindings/fortran/gen_f03.py granula.h $@

$(FDIR)/granula_c.o: $(FDIR)/granula_c.f90
	$(GFORTRAN) $(FFLAGS_GR) -J$(FDIR) -c $< -o $@

$(FDIR)/granula.o: bindings/fortran/granula.f90 $(FDIR)/granula_c.o
	$(GFORTRAN) $(FFLAGS_GR) -J$(FDIR) -c $< -o $@

fortran-module: $(FDIR)/granula.o

FMODS := $(FDIR)/granula_c.o $(FDIR)/granula.o
FPROGS := $(FDIR)/test_granula $(FDIR)/test_collision $(FDIR)/test_coupler $(FDIR)/example_settle

# the C half of the Fortran-vs-C comparison, built like an example
$(FDIR)/collision_c.o: bindings/fortran/collision_c.c $(B)/stage/.stamp
	@mkdir -p $(FDIR)
	$(CC) -std=c11 -O2 -Wall -Wextra -pedantic $$($(FSTAGE) --cflags granula) -c $< -o $@

$(FDIR)/test_collision: bindings/fortran/test_collision.f90 $(FMODS) $(FDIR)/collision_c.o $(B)/stage/.stamp
	$(GFORTRAN) $(FFLAGS_GR) -I$(FDIR) $< $(FMODS) $(FDIR)/collision_c.o -o $@ \
	  $$($(FSTAGE) --libs granula) -Wl,-rpath,$(CURDIR)/$(B)/stage/lib

# the coupled settling sphere (and its checkpointed restart) against C, the same way
$(FDIR)/coupler_c.o: bindings/fortran/coupler_c.c $(B)/stage/.stamp
	@mkdir -p $(FDIR)
	$(CC) -std=c11 -O2 -Wall -Wextra -pedantic $$($(FSTAGE) --cflags granula) -c $< -o $@

$(FDIR)/test_coupler: bindings/fortran/test_coupler.f90 $(FMODS) $(FDIR)/coupler_c.o $(B)/stage/.stamp
	$(GFORTRAN) $(FFLAGS_GR) -I$(FDIR) $< $(FMODS) $(FDIR)/coupler_c.o -o $@ \
	  $$($(FSTAGE) --libs granula) -Wl,-rpath,$(CURDIR)/$(B)/stage/lib

$(FDIR)/%: bindings/fortran/%.f90 $(FMODS) $(B)/stage/.stamp
	$(GFORTRAN) $(FFLAGS_GR) -I$(FDIR) $< $(FMODS) -o $@ \
	  $$($(FSTAGE) --libs granula) -Wl,-rpath,$(CURDIR)/$(B)/stage/lib

# the program of docs/fortran.md, extracted so that the page stays correct
$(FDIR)/doc_fortran.f90: docs/fortran.md
	@mkdir -p $(FDIR)
	awk '/^```fortran$$/ {on=1; next} /^```/ {on=0} on' $< > $@

$(FDIR)/doc_fortran: $(FDIR)/doc_fortran.f90 $(FMODS) $(B)/stage/.stamp
	$(GFORTRAN) $(FFLAGS_GR) -I$(FDIR) $< $(FMODS) -o $@ \
	  $$($(FSTAGE) --libs granula) -Wl,-rpath,$(CURDIR)/$(B)/stage/lib

test-fortran: $(FPROGS) $(FDIR)/doc_fortran
	@for p in $(FPROGS) $(FDIR)/doc_fortran; do echo "== $$p"; (cd $(FDIR) && $(CURDIR)/$$p) || exit 1; done

EXTRA_CHECKS += test-fortran

# Python: the generated block of granula.py must match granula.h; the test
# runs with NumPy and again on the plain-list code path.
test-python: $(B)/stage/.stamp
	$(PYTHON3) bindings/python/gen_ctypes.py --check granula.h bindings/python/granula.py
	$(PYTHON3) bindings/python/test_granula.py
	GRANULA_PY_NO_NUMPY=1 $(PYTHON3) bindings/python/test_granula.py

EXTRA_CHECKS += test-python

# The C++ RAII example (built by test-examples through pkg-config) is run.
test-cxx-raii: test-examples
	@mkdir -p $(B)/examples/out
	$(B)/examples/cxx_raii $(B)/examples/out

EXTRA_CHECKS += test-cxx-raii
