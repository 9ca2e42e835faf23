# Drained triaxial tests (tests/validate/triaxial_validate.c): deviator
# stress and volumetric strain against axial strain, one block per run
# (thesis Fig. 4-4).
if (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) { set terminal pngcairo size 900,420 noenhanced font ",10" } else { set terminal png size 900,420 noenhanced }
set output png
set datafile separator ","
set grid
set key top right font ",8"
f = out."/triax_stress_strain.csv"
stats f nooutput
nb = STATS_blocks
set multiplot layout 1,2
set xlabel "axial strain"
set ylabel "q (kPa)"
plot for [i=0:nb-1] f index i using 1:3 with lines lw 1.5 title columnheader(1)
set ylabel "volumetric strain (compression +)"
set key bottom left
plot for [i=0:nb-1] f index i using 1:2 with lines lw 1.5 title columnheader(1)
unset multiplot
