# Observed convergence of the fluid grid (tests/validate/grid_refinement.c).
load "tests/validate/plots/common.gp"
set logscale xy
set xlabel "cells across the channel, ny"
set ylabel "max |u - u_exact| / scale"
set key top right
set xrange [6:170]
set format y "%.0e"
f(x) = 0.05 * (8.0 / x)**2
plot out."/grid_refinement.csv" using 1:2 with linespoints lw 2 title "plane Poiseuille", \
     out."/grid_refinement.csv" using 1:3 with linespoints lw 2 title "Darcy-Brinkman, lH = 8", \
     f(x) with lines dt 2 lc rgb "black" title "slope 2"
