# granula -- Makefile in the manner of zlib's and libdeflate's.
# Targets: all install uninstall check demo bench validate clean
# Variables: PREFIX DESTDIR CC OPT CFLAGS LDFLAGS

VERSION := $(shell sed -n 's/^\#define GRANULA_VERSION_STRING "\(.*\)"/\1/p' granula.h)
MAJOR   := $(shell sed -n 's/^\#define GRANULA_VERSION_MAJOR \([0-9]*\)/\1/p' granula.h)

PREFIX     ?= /usr/local
LIBDIR     ?= $(PREFIX)/lib
INCLUDEDIR ?= $(PREFIX)/include
DESTDIR    ?=

CC      ?= cc
CXX     ?= c++
OPT     ?= -O3 -march=native
WARN    := -Wall -Wextra -pedantic -Wshadow -Wstrict-prototypes -Wmissing-prototypes
CFLAGS  ?=
BASEFLAGS := -std=c11 -D_POSIX_C_SOURCE=200809L $(OPT) $(WARN) -fPIC -fvisibility=hidden -pthread $(CFLAGS)
LIBS    := -lz -lm -pthread

B := build
SRCS := $(sort $(wildcard src/*/*.c))
HDRS := granula.h $(wildcard src/*/*.h)
OBJS := $(SRCS:%.c=$(B)/obj/%.o)

SONAME  := libgranula.so.$(MAJOR)
SHARED  := $(B)/libgranula.so.$(VERSION)
STATIC  := $(B)/libgranula.a

.PHONY: all install uninstall check demo bench validate clean deps-check deps-demo deps-bench deps-validate \
        stage test-header test-symbols test-install test-examples test-unit
.DELETE_ON_ERROR:

all: $(STATIC) $(SHARED)

$(B)/obj/%.o: %.c $(HDRS)
	@mkdir -p $(dir $@)
	$(CC) $(BASEFLAGS) -DGRANULA_BUILDING -c $< -o $@

$(STATIC): $(OBJS)
	@mkdir -p $(B)
	rm -f $@
	ar rcs $@ $(OBJS)

$(SHARED): $(OBJS) src/granula.map
	$(CC) -shared -Wl,-soname,$(SONAME) -Wl,--version-script=src/granula.map -Wl,--no-undefined \
	  $(LDFLAGS) -o $@ $(OBJS) $(LIBS)
	ln -sf libgranula.so.$(VERSION) $(B)/$(SONAME)
	ln -sf $(SONAME) $(B)/libgranula.so

install: all
	install -d $(DESTDIR)$(LIBDIR)/pkgconfig $(DESTDIR)$(INCLUDEDIR)
	install -m 644 granula.h $(DESTDIR)$(INCLUDEDIR)/granula.h
	install -m 644 $(STATIC) $(DESTDIR)$(LIBDIR)/libgranula.a
	install -m 755 $(SHARED) $(DESTDIR)$(LIBDIR)/libgranula.so.$(VERSION)
	ln -sf libgranula.so.$(VERSION) $(DESTDIR)$(LIBDIR)/$(SONAME)
	ln -sf $(SONAME) $(DESTDIR)$(LIBDIR)/libgranula.so
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@LIBDIR@|$(patsubst $(PREFIX)%,$${prefix}%,$(LIBDIR))|' -e 's|@INCLUDEDIR@|$(patsubst $(PREFIX)%,$${prefix}%,$(INCLUDEDIR))|' \
	    -e 's|@VERSION@|$(VERSION)|' pkgconfig/granula.pc.in > $(DESTDIR)$(LIBDIR)/pkgconfig/granula.pc
	chmod 644 $(DESTDIR)$(LIBDIR)/pkgconfig/granula.pc

uninstall:
	rm -f $(DESTDIR)$(INCLUDEDIR)/granula.h $(DESTDIR)$(LIBDIR)/libgranula.a \
	      $(DESTDIR)$(LIBDIR)/libgranula.so.$(VERSION) $(DESTDIR)$(LIBDIR)/$(SONAME) \
	      $(DESTDIR)$(LIBDIR)/libgranula.so $(DESTDIR)$(LIBDIR)/pkgconfig/granula.pc

# ---------------------------------------------------------------- dependencies
deps-check:
	@sh .ci/deps.sh check
deps-demo:
	@sh .ci/deps.sh demo
deps-bench:
	@sh .ci/deps.sh bench
deps-validate:
	@sh .ci/deps.sh validate

# Fragments mk/*.mk add their own rules and append targets to EXTRA_CHECKS
# (run by make check after the unit tests).
EXTRA_CHECKS :=
-include $(sort $(wildcard mk/*.mk))

# ---------------------------------------------------------------- staged install
# A private install tree: examples and the Fortran/Python bindings are built
# against it through pkg-config, which tests the installed header and .pc.
STAGE := $(CURDIR)/$(B)/stage
PKGCFG := PKG_CONFIG_PATH=$(STAGE)/lib/pkgconfig pkg-config

stage: $(B)/stage/.stamp
$(B)/stage/.stamp: $(STATIC) $(SHARED) pkgconfig/granula.pc.in granula.h
	rm -rf $(B)/stage
	$(MAKE) --no-print-directory install PREFIX=$(STAGE) DESTDIR= >/dev/null
	touch $@

# ---------------------------------------------------------------- examples
EXAMPLES := $(patsubst examples/%.c,$(B)/examples/%,$(wildcard examples/*.c))
EXAMPLES_CXX := $(patsubst examples/%.cpp,$(B)/examples/%,$(wildcard examples/*.cpp))

$(B)/examples/%: examples/%.c $(B)/stage/.stamp
	@mkdir -p $(dir $@)
	$(CC) -std=c11 -O2 -Wall -Wextra -pedantic $< -o $@ $$($(PKGCFG) --cflags granula) \
	  $$($(PKGCFG) --libs granula) -Wl,-rpath,$(STAGE)/lib -lm

$(B)/examples/%: examples/%.cpp $(B)/stage/.stamp
	@mkdir -p $(dir $@)
	$(CXX) -std=c++17 -O2 -Wall -Wextra -pedantic $< -o $@ $$($(PKGCFG) --cflags granula) \
	  $$($(PKGCFG) --libs granula) -Wl,-rpath,$(STAGE)/lib

test-examples: $(EXAMPLES) $(EXAMPLES_CXX)
	@echo "examples built through pkg-config: $(notdir $(EXAMPLES) $(EXAMPLES_CXX))"
	@for d in 0 1 2; do o=$(B)/examples/porous_bed_$$d.txt; \
	  $(B)/examples/porous_bed 1e-6 $$d > $$o || { cat $$o; exit 1; }; tail -4 $$o | head -2; done

# ---------------------------------------------------------------- tests
TEST_SRCS := $(sort $(wildcard tests/test_*.c))
TEST_OBJS := $(TEST_SRCS:%.c=$(B)/obj/%.o)
TEST_CFLAGS := -std=c11 -D_POSIX_C_SOURCE=200809L -O2 -g -Wall -Wextra -pedantic -pthread \
	       $$(pkg-config --cflags check) -I. -Isrc
TEST_LIBS := $$(pkg-config --libs check) $(LIBS)

# One runner; each tests/test_NAME.c defines Suite *granula_suite_NAME(void).
$(B)/tests/suites.h: $(TEST_SRCS)
	@mkdir -p $(dir $@)
	@for f in $(TEST_SRCS); do n=$$(basename $$f .c); n=$${n#test_}; \
	  echo "X($$n)"; done > $@

$(B)/obj/tests/%.o: tests/%.c $(HDRS) tests/check_util.h tests/check_memstream.h $(wildcard tests/validate/*.h)
	@mkdir -p $(dir $@)
	$(CC) $(TEST_CFLAGS) -c $< -o $@

$(B)/obj/tests/main.o: tests/main.c $(B)/tests/suites.h tests/check_util.h
	@mkdir -p $(dir $@)
	$(CC) $(TEST_CFLAGS) -I$(B)/tests -c $< -o $@

$(B)/tests/run: $(B)/obj/tests/main.o $(TEST_OBJS) $(STATIC)
	$(CC) -o $@ $(B)/obj/tests/main.o $(TEST_OBJS) $(STATIC) $(TEST_LIBS)

# The header alone must compile as strict C11 and as C++.
test-header:
	@mkdir -p $(B)/tests
	printf '#include "granula.h"\nint main(void) { return granula_version_number() > 0 ? 0 : 1; }\n' > $(B)/tests/hdr.c
	$(CC) -std=c11 -pedantic -Wall -Wextra -Wstrict-prototypes -Werror -I. -fsyntax-only $(B)/tests/hdr.c
	printf '#include "granula.h"\nint main() { granula_ctx *c = 0; return granula_ctx_create(0, 0, &c); }\n' > $(B)/tests/hdr.cpp
	$(CXX) -std=c++11 -pedantic -Wall -Wextra -Werror -I. -fsyntax-only $(B)/tests/hdr.cpp

# Only granula_* may be exported by the shared library; the soname is MAJOR.
test-symbols: $(SHARED)
	sh tests/check_symbols.sh $(SHARED) $(SONAME)

# make install / uninstall with PREFIX and DESTDIR put exactly the expected
# files in place and take them all away again; a static link through
# pkg-config --static works.
test-install: all
	sh tests/check_install.sh "$(MAKE)" $(VERSION) $(MAJOR)

test-unit: $(B)/tests/run
	$(B)/tests/run

check: deps-check
	@$(MAKE) --no-print-directory all
	@$(MAKE) --no-print-directory test-header test-symbols test-install test-examples
	@$(MAKE) --no-print-directory test-unit
	@$(if $(strip $(EXTRA_CHECKS)),$(MAKE) --no-print-directory $(EXTRA_CHECKS),true)

# ---------------------------------------------------------------- demo, bench, validate
demo: deps-demo
	@$(MAKE) --no-print-directory $(B)/examples/column_collapse
	$(B)/examples/column_collapse

BENCHES := $(patsubst bench/%.c,$(B)/bench/%,$(wildcard bench/bench_*.c))
$(B)/bench/%: bench/%.c $(STATIC) $(wildcard bench/*.h)
	@mkdir -p $(dir $@)
	$(CC) -std=c11 -D_POSIX_C_SOURCE=200809L $(OPT) -Wall -Wextra -I. -Isrc $< -o $@ $(STATIC) $(LIBS)

bench: deps-bench $(BENCHES)
	@for b in $(BENCHES); do echo "== $$b"; $$b || exit 1; done

VALIDATES := $(patsubst tests/validate/%.c,$(B)/validate/%,$(wildcard tests/validate/*.c))
$(B)/validate/%: tests/validate/%.c $(STATIC) $(wildcard tests/validate/*.h)
	@mkdir -p $(dir $@)
	$(CC) -std=c11 -D_POSIX_C_SOURCE=200809L $(OPT) -Wall -Wextra -I. -Isrc $< -o $@ $(STATIC) $(LIBS)

# Every validation run goes to the end, then the failures are listed and
# docs/validation.md is rewritten from the rows the programs left in
# $(B)/validate/out (tests/validate/report.h).  VALIDATE_ONLY="a b" runs a
# subset (the rows of earlier runs of the others stay in the report).
VALIDATE_OUT := $(B)/validate/out
VALIDATE_RUN := $(if $(VALIDATE_ONLY),$(addprefix $(B)/validate/,$(VALIDATE_ONLY)),$(VALIDATES))
validate: deps-validate $(VALIDATE_RUN)
	@mkdir -p $(VALIDATE_OUT); t0=$$(date +%s); fail=""; \
	 for v in $(VALIDATE_RUN); do echo "== $$v"; \
	   GRANULA_VALIDATE_OUT=$(VALIDATE_OUT) $$v || fail="$$fail $$(basename $$v)"; done; \
	 sh tests/validate/report.sh $(VALIDATE_OUT) $$(( $$(date +%s) - t0 )); \
	 if [ -n "$$fail" ]; then echo "validate: FAILED:$$fail"; exit 1; else echo "validate: all passed"; fi

clean:
	rm -rf $(B)
