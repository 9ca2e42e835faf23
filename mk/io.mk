# VTK XML output read back with VTK's own readers (Debian's python3-vtk9,
# listed in .ci/deps.d/check-io.txt), through the Python binding.
# The C-only round trip (zlib blocks inflated in C) is the Check suite `io`.
PYTHON3 ?= /usr/bin/python3

.PHONY: test-vtk
test-vtk: $(B)/stage/.stamp
	$(PYTHON3) bindings/python/test_vtk.py

EXTRA_CHECKS += test-vtk

# The picture of docs/paraview.md, from a real run (not part of make check:
# needs an X server; on a headless machine apt-get install xvfb xauth).
.PHONY: docs-screenshot
docs-screenshot: $(B)/stage/.stamp
	xvfb-run -a $(PYTHON3) bindings/python/render_demo.py $(B)/demo-pile docs/paraview-force-chains.png
