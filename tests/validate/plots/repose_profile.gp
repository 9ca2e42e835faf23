# Angle of repose (tests/validate/repose_validate.c): the deposit surface
# from contact points, one block per run, with a line of the thesis's
# 31.3 deg slope from the crest of the first profile.
if (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) { set terminal pngcairo size 800,400 noenhanced font ",10" } else { set terminal png size 800,400 noenhanced }
set output png
set datafile separator ","
set grid
set key top right font ",9"
f = out."/repose_profile.csv"
stats f nooutput
nb = STATS_blocks
set xlabel "x (m), back wall at 0, gate at 0.05"
set ylabel "surface height (m)"
set size ratio -1
set xrange [0:0.16]
set yrange [0:0.06]
stats f index 0 using 2 nooutput
h0 = STATS_max
t = tan(31.3 * pi / 180)
g(x) = h0 - t * x
plot for [i=0:nb-1] f index i using 1:2 with linespoints pt 7 ps 0.4 lw 1.5 title columnheader(1), \
     (g(x) > 0.004 ? g(x) : 1/0) with lines dt 2 lw 2 lc rgb "black" title "31.3 deg (thesis)"
