# VTK XML output read back with VTK's own readers (Debian's python3-vtk9,
# listed in .ci/deps.d/check-io.txt), through the Python binding.
# The C-only round trip (zlib blocks inflated in C) is the Check suite `io`.
PYTHON3 ?= /usr/bin/python3

.PHONY: test-vtk
test-vtk: $(B)/stage/.stamp
	$(PYTHON3) bindings/python/test_vtk.py

EXTRA_CHECKS += test-vtk

# The C code of docs/paraview.md must compile against the installed header:
# it is wrapped in a function taking the variables it uses.
.PHONY: test-docs-io
test-docs-io: $(B)/stage/.stamp
	@mkdir -p $(B)/docs
	@{ printf '#include <granula.h>\n#include <stdio.h>\n'; \
	   printf 'void paraview_md(granula_ctx *ctx, granula_particles *ps, int nframes, int steps_per_frame);\n'; \
	   printf 'void paraview_md(granula_ctx *ctx, granula_particles *ps, int nframes, int steps_per_frame) {\n'; \
	   awk '/^```c$$/ {on=1; next} /^```/ {on=0} on' docs/paraview.md; printf '}\n'; } > $(B)/docs/paraview_md.c
	$(CC) -std=c11 -Wall -Wextra -pedantic -Werror -Wno-unused-result -fsyntax-only \
	  $$(PKG_CONFIG_PATH=$(CURDIR)/$(B)/stage/lib/pkgconfig pkg-config --cflags granula) $(B)/docs/paraview_md.c
	@echo "docs/paraview.md: C example compiles"

EXTRA_CHECKS += test-docs-io

# The picture of docs/paraview.md, from a real run (not part of make check:
# needs an X server; on a headless machine apt-get install xvfb xauth).
.PHONY: docs-screenshot
docs-screenshot: $(B)/stage/.stamp
	xvfb-run -a $(PYTHON3) bindings/python/render_demo.py $(B)/demo-pile docs/paraview-force-chains.png
