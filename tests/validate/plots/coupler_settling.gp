# Single-sphere settling against the mesh ratio (tests/validate/coupler_settling.c; thesis Fig. 6-9).
if (!exists("out")) out = "build/validate/out"
if (!exists("png")) png = "coupler_settling.png"
set terminal pngcairo size 800,500 font ",10"
set output png
set termoption noenhanced
set xlabel "D_mesh / D"
set ylabel "terminal slip / 0.2815 m/s (Eq. 6.20)"
set key bottom right
set grid
set yrange [0.4:1.05]
set arrow from 5, graph 0 to 5, graph 1 nohead dt 3 lc "gray"
plot out."/coupler_settling.csv" using 1:2 with linespoints pt 7 title "centroid", \
     "" using 1:3 with linespoints pt 5 title "overlap", \
     1 with lines lc "black" dt 2 title "Eq. 6.20"
