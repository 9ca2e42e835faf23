# Fixed beds (tests/validate/coupler_permeameter.c): hydraulic gradient over Ergun's against Re.
# Blocks (gnuplot index): 0-2 sample A (DF thesis, DF 1994, Ergun/Wen-Yu), 3-5 sample B.
if (!exists("out")) out = "build/validate/out"
if (!exists("png")) png = "coupler_permeameter.png"
set terminal pngcairo size 800,500 font ",10"
set output png
set termoption noenhanced
set logscale x
set xlabel "Re = rho_f d V / mu"
set ylabel "i / Ergun i (Eq. 6.3) at the same V"
set key outside right
set grid
f = out."/coupler_permeameter.csv"
plot f index 0 using 3:($4/$5) with linespoints pt 7 lc 1 title "A, Di Felice (thesis)", \
     f index 1 using 3:($4/$5) with linespoints pt 5 lc 2 title "A, Di Felice (1994)", \
     f index 2 using 3:($4/$5) with linespoints pt 9 lc 3 title "A, Ergun/Wen-Yu", \
     f index 3 using 3:($4/$5) with linespoints pt 6 lc 1 dt 2 title "B, Di Felice (thesis)", \
     f index 4 using 3:($4/$5) with linespoints pt 4 lc 2 dt 2 title "B, Di Felice (1994)", \
     f index 5 using 3:($4/$5) with linespoints pt 8 lc 3 dt 2 title "B, Ergun/Wen-Yu", \
     f index 0 using 3:($6/$5) with lines lc "black" dt 3 title "Trussell-Chang / Ergun (A)", \
     f index 3 using 3:($6/$5) with lines lc "gray" dt 3 title "Trussell-Chang / Ergun (B)"
