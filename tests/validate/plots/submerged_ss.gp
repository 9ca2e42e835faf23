# Submerged (SS2) and dry (SD2) column collapse at a = 3.3, same program
# (tests/validate/submerged_ss.c).  Data: $out/submerged_ss.csv, block 0 dry, block 1 submerged;
# columns (tests/validate/submerged_common.h): 1 t 2 T 3 runout 4 height 5 ke 6 base_min 7 base_max
# 8 base_mean 9 mass_min 10 mass_max 11 sigzz_base 12 ex_max 13 ex_min 14 mean_max 15 mean_min
# 16 int_min 17 int_max 18 overlap 19 wl_all 20 wl_col 21 wl_base.
if (!exists("out")) out = "build/validate/out"
if (!exists("png")) png = "submerged_ss.png"
load "tests/validate/plots/common.gp"
set terminal pngcairo size 1400,440 noenhanced font ",9"
set output png
set multiplot layout 1,3
set key top left
set xlabel "T = t (g/H0)^(1/2)"
set ylabel "(L - L0)/L0"
set title "runout, a = 3.3"
plot out."/submerged_ss.csv" index 0 using 2:3 with lines lw 2 title "dry", \
     "" index 1 using 2:3 with lines lw 2 title "submerged"
set ylabel "u_e / p0"
set yrange [-0.6:0.8]
set title "excess pore pressure, submerged (cells with grains)"
set key top right
plot out."/submerged_ss.csv" index 1 using 2:12 with lines lt 3 lw 1 title "max over the last 0.1 T, every fluid step", \
     "" index 1 using 2:13 with lines lt 3 lw 1 notitle, \
     "" index 1 using 2:10 with points pt 7 ps 0.4 lt 4 title "max / min at the sample instants", \
     "" index 1 using 2:9 with points pt 7 ps 0.4 lt 4 notitle, \
     "" index 1 using 2:14 with lines lw 2 lt 1 title "max / min of the field averaged over 0.1 T", \
     "" index 1 using 2:15 with lines lw 2 lt 1 notitle, \
     "" index 1 using 2:8 with lines lw 2 lt 2 dt 2 title "base row under the column, mean", \
     0.04 with lines lt 0 lw 2 title "thesis max 0.04", -0.04 with lines lt 0 lw 2 notitle
set ylabel "load on the water (0.1 T means)"
set yrange [-0.1:0.6]
set title "weight handed to the water, submerged"
plot out."/submerged_ss.csv" index 1 using 2:19 with lines lw 2 lt 1 title "share of the free grains' buoyant weight", \
     "" index 1 using 2:20 with lines lw 2 lt 2 title "grains above the footprint x < L0, per area / p0", \
     "" index 1 using 2:21 with lines lw 2 lt 3 dt 2 title "base-row excess under the column / p0", \
     0.04 with lines lt 0 lw 2 title "thesis max excess 0.04"
unset multiplot
