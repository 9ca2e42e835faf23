# k-epsilon channel friction coefficient against Dean 1978 (tests/validate/grid_k_epsilon.c).
load "tests/validate/plots/common.gp"
set logscale x
set xlabel "bulk Reynolds number Re_m = 2 delta U_m / nu"
set ylabel "friction coefficient Cf"
set format x "%.0e"
dean(x) = 0.073 * x**(-0.25)
plot [2e4:1e6] dean(x) with lines lw 2 lc rgb "black" title "Dean (1978): 0.073 Re_m^-1/4", \
     "<awk '$2 == 20' ".out."/grid_k_epsilon.csv" using 4:5 with points pt 7 ps 1.5 title "granula, 20 cells", \
     "<awk '$2 == 40' ".out."/grid_k_epsilon.csv" using 4:5 with points pt 5 ps 1.5 title "granula, 40 cells"
