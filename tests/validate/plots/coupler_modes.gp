# Speed against error (tests/validate/coupler_modes.c).  CSV columns: case interval mode method
# error wall_s ns; index 0 = settling, index 1 = sedimentation; mode 1 seq, 2 conc; method 1
# centroid, 2 overlap.  Labels give the interval.
if (!exists("out")) out = "build/validate/out"
if (!exists("png")) png = "coupler_modes.png"
set terminal pngcairo size 900,450 font ",10"
set output png
set termoption noenhanced
f = out."/coupler_modes.csv"
sel(mo, me, v) = ($3 == mo && $4 == me) ? v : NaN
set multiplot layout 1,2
set logscale y
set grid
set key top right font ",8"
set title "sedimentation segment (0.05 m prism)"
set xlabel "ns per particle-step (fluid included)"
set ylabel "error vs sequential/overlap/interval 10"
plot f index 1 using 7:(sel(1,1,$5)) with points pt 7 ps 1.3 title "seq, centroid", \
     f index 1 using 7:(sel(1,2,$5)) with points pt 5 ps 1.3 title "seq, overlap", \
     f index 1 using 7:(sel(2,1,$5)) with points pt 6 ps 1.3 title "conc, centroid", \
     f index 1 using 7:(sel(2,2,$5)) with points pt 4 ps 1.3 title "conc, overlap", \
     f index 1 using 7:($5 > 0 ? $5 : NaN):(sprintf("%d", $2)) with labels offset 1.2,0.6 font ",8" notitle
set title "single-sphere settling"
set xlabel "wall s for 0.2 s"
set ylabel "|slip / 0.2815 - 1|"
plot f index 0 using 6:(sel(1,1,$5)) with points pt 7 ps 1.3 title "seq, centroid", \
     f index 0 using 6:(sel(1,2,$5)) with points pt 5 ps 1.3 title "seq, overlap", \
     f index 0 using 6:(sel(2,1,$5)) with points pt 6 ps 1.3 title "conc, centroid", \
     f index 0 using 6:(sel(2,2,$5)) with points pt 4 ps 1.3 title "conc, overlap", \
     f index 0 using 6:5:(sprintf("%d", $2)) with labels offset 1.2,0.6 font ",8" notitle
unset multiplot
