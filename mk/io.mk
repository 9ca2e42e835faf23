# VTK XML output read back with VTK's own readers (Debian's python3-vtk9,
# listed in .ci/deps.d/check-io.txt), through the Python binding.
# The C-only round trip (zlib blocks inflated in C) is the Check suite `io`.
PYTHON3 ?= /usr/bin/python3

.PHONY: test-vtk
test-vtk: $(B)/stage/.stamp
	$(PYTHON3) bindings/python/test_vtk.py

EXTRA_CHECKS += test-vtk
