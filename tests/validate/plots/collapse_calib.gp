# Runout and deposit height against aspect ratio at eta = 0.2 and 0.1 with
# Lube et al. (2005), thesis Eqs. 2.1-2.2.  Data: collapse_validate (part calib).
if (!exists("out")) out = "build/validate/out"
if (!exists("png")) png = "collapse_calib.png"
set terminal pngcairo size 800,500 font ",10"
set output png
set datafile separator ","
set key top left
set logscale xy
set xrange [0.4:12]
set multiplot layout 1,2
set xlabel "a = H0/L0"
set ylabel "(L_f - L0)/L0"
set yrange [0.3:20]
lube_lo(x) = x <= 1.8 ? 1.2*x : 1/0
lube_hi(x) = x > 2.8 ? 1.9*x**(2.0/3) : 1/0
lube_t1(x) = (x > 1.8 && x <= 2.8) ? 1.2*x : 1/0
lube_t2(x) = (x > 1.8 && x <= 2.8) ? 1.9*x**(2.0/3) : 1/0
set samples 400
plot out."/collapse_calib.csv" skip 1 using 1:2:3:4 with yerrorbars pt 7 lc rgb "black" title "granula eta = 0.2", \
     out."/collapse_calib.csv" skip 1 using 1:8 with points pt 6 lc rgb "gray40" title "granula eta = 0.1", \
     lube_lo(x) lw 2 lc rgb "red" title "Lube 1.2 a", \
     lube_hi(x) lw 2 lc rgb "blue" title "Lube 1.9 a^{2/3}", \
     lube_t1(x) dt 2 lc rgb "red" notitle, lube_t2(x) dt 2 lc rgb "blue" notitle
set ylabel "H_f/L0"
set yrange [0.3:5]
lh(x) = x <= 1.15 ? x : x**0.4
plot out."/collapse_calib.csv" skip 1 using 1:5:6:7 with yerrorbars pt 7 lc rgb "black" title "granula eta = 0.2", \
     out."/collapse_calib.csv" skip 1 using 1:9 with points pt 6 lc rgb "gray40" title "granula eta = 0.1", \
     lh(x) lw 2 lc rgb "red" title "Lube a (a<=1.15), a^{2/5}"
unset multiplot
