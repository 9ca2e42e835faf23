# Triaxial sweep in theta (tests/validate/triaxial_validate.c): peak and
# constant-volume friction angles, ours and the thesis's Table 4-2; right:
# q/p0 (p0 = 100 kPa) of the sweep runs.
if (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) { set terminal pngcairo size 900,420 noenhanced font ",10" } else { set terminal png size 900,420 noenhanced }
set output png
set datafile separator ","
set grid
set multiplot layout 1,2
set xlabel "theta (deg)"
set ylabel "friction angle (deg)"
set key top left font ",8"
a = out."/triax_theta.csv"
plot a using 1:2 every ::1 with linespoints pt 7 lw 2 lc rgb "#c03020" title "phi_peak, granula", \
     a using 1:4 every ::1 with linespoints pt 6 dt 2 lw 2 lc rgb "#c03020" title "phi_peak, thesis", \
     a using 1:3 every ::1 with linespoints pt 5 lw 2 lc rgb "#2050c0" title "phi_cv, granula", \
     a using 1:5 every ::1 with linespoints pt 4 dt 2 lw 2 lc rgb "#2050c0" title "phi_cv, thesis"
c = out."/triax_theta_curves.csv"
stats c nooutput
nb = STATS_blocks
set xlabel "axial strain"
set ylabel "q / p0"
set key top right font ",8"
plot for [i=0:nb-1] c index i using 1:($3/100.0) with lines lw 1.5 title columnheader(1)
unset multiplot
