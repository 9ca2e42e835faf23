# Batch sedimentation (tests/validate/coupler_sedimentation.c): base stresses over rho_f g H.
# gnuplot -e "out='DIR'; png='FILE.png'" tests/validate/plots/coupler_sedimentation.gp (from the repository root)
if (!exists("out")) out = "build/validate/out"
if (!exists("name")) name = "coupler_sedimentation"
if (!exists("png")) png = name.".png"
load "tests/validate/plots/common.gp"
set xlabel "t (s)"
set ylabel "stress / (rho_f g H)"
set key bottom right
set yrange [-0.15:*]
plot out."/".name.".csv" using 1:2 with lines lw 2 title "base excess pore pressure u", \
     "" using 1:4 with lines lw 1.5 title "floor contact stress F/S", \
     "" using 1:5 with lines lw 1.5 dt 2 title "total (u + F/S), Eq. 6.24", \
     out."/".name."_fit.csv" using 1:3 with lines lc "black" dt 3 title "analytic (1-n)(rho_s-rho_f)/rho_f H_s/H", \
     "" using 1:2 with lines lc "red" dt 4 title "linear dissipation fit"
