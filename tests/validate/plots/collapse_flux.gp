# Normalized kinetic-energy flux through sections A-E, a = 3.3 (Zhao thesis
# Eq. 5.14, Fig. 5-27a).
if (!exists("out")) out = "build/validate/out"
if (!exists("png")) png = "collapse_flux.png"
set terminal pngcairo size 800,500 font ",10"
set output png
set datafile separator ","
set key top right
set xlabel "[T] = t / sqrt(H0/g)"
set ylabel "P = (dE/E0) / (dt/sqrt(H0/g))"
set xrange [0:5]
plot for [k=2:6] out."/collapse_flux.csv" skip 1 using 1:k with lines lw 2 title sprintf("%s (x = %d L0)", substr("ABCDE", k-1, k-1), k-1)
