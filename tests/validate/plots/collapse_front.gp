# Runout of the 99%/1% front against normalized time for each aspect ratio
# (Zhao thesis Fig. 5-11).  Blocks of collapse_front.csv: one per a.
if (!exists("out")) out = "build/validate/out"
if (!exists("png")) png = "collapse_front.png"
set terminal pngcairo size 800,500 font ",10"
set output png
set datafile separator ","
set key top left
set xlabel "[T] = t / sqrt(H0/g)"
set ylabel "(x_f - L0)/L0"
set xrange [0:8]
stats out."/collapse_front.csv" nooutput
nb = STATS_blocks
plot for [i=0:nb-1] out."/collapse_front.csv" index i using 1:2 with lines lw 2 title "a = ".word("0.5 1 2 3.3 5 10", i+1)
