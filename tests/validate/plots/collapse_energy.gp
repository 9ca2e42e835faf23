# Energy history of the a = 3.3 collapse (Zhao thesis Fig. 5-20, 5-22).
if (!exists("out")) out = "build/validate/out"
if (!exists("png")) png = "collapse_energy.png"
set terminal pngcairo size 800,500 font ",10"
set output png
set datafile separator ","
set key center right
set xlabel "[T] = t / sqrt(H0/g)"
set ylabel "E / E0,  E0 = M g H0 / 2"
set y2label "E_{k,rot} / E0  (x 100)"
set y2tics
set ytics nomirror
set xrange [0:*]
plot out."/collapse_energy.csv" skip 1 using 1:2 with lines lw 2 title "E_p", \
     "" skip 1 using 1:3 with lines lw 2 title "E_{k,trans}", \
     "" skip 1 using 1:5 with lines lw 2 title "E_{diss} = E0 - E_p - E_k", \
     "" skip 1 using 1:($4*100) axes x1y2 with lines lw 2 dt 2 title "E_{k,rot} x 100 (right axis)"
