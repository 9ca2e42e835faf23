# Profile of the kinetic-energy flux over the flow depth at section B
# (x = 2 L0), a = 3.3, averaged over windows of 0.5 [T] (Zhao thesis Fig. 5-29a).
if (!exists("out")) out = "build/validate/out"
if (!exists("png")) png = "collapse_fluxprof.png"
set terminal pngcairo size 800,500 font ",10"
set output png
set datafile separator ","
set key top right
set xlabel "P per layer (Eq. 5.14)"
set ylabel "height / h_B(t)"
set yrange [0:1]
stats out."/collapse_fluxprof.csv" nooutput
nb = STATS_blocks
plot for [i=0:(nb < 8 ? nb-1 : 7)] out."/collapse_fluxprof.csv" index i using 2:1 with linespoints lw 2 \
     title sprintf("[T] = %.1f-%.1f", 0.5*i, 0.5*(i+1))
