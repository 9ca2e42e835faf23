# Submerged (SS2-like) and dry column collapse at the same aspect ratio, same program
# (tests/validate/submerged_ss.c).  Data: $out/submerged_ss.csv, block 0 dry, block 1 submerged;
# columns t T runout height ke base_min base_max base_mean mass_min mass_max sigzz_base.
if (!exists("out")) out = "build/validate/out"
if (!exists("png")) png = "submerged_ss.png"
set terminal pngcairo size 900,420 font ",9"
set output png
set multiplot layout 1,2
set key top left
set xlabel "T = t (g/H_0)^{1/2}"
set ylabel "(L - L_0)/L_0"
set title "runout, a = 3.3"
plot out."/submerged_ss.csv" index 0 using 2:3 with lines lw 2 title "dry", \
     "" index 1 using 2:3 with lines lw 2 title "submerged"
set ylabel "u_e / p_0"
set title "excess pore pressure, submerged"
set key top right
plot out."/submerged_ss.csv" index 1 using 2:8 with lines lw 2 title "base row, mean", \
     "" index 1 using 2:7 with lines lt 3 title "base row, max cell", \
     "" index 1 using 2:10 with lines lt 4 dt 2 title "grain-filled cells, max", \
     "" index 1 using 2:9 with lines lt 5 dt 2 title "grain-filled cells, min", \
     0.04 with lines lt 0 title "thesis max 0.04"
unset multiplot
