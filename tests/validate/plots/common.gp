# Shared settings of the validation plots; each plot script starts with
#   load "tests/validate/plots/common.gp"
# (report.sh runs gnuplot from the repository root with out = data dir, png = image path).
if (strstrt(GPVAL_TERMINALS, "pngcairo") > 0) { set terminal pngcairo size 800,500 noenhanced font ",11" } else { set terminal png size 800,500 noenhanced }
set output png
set grid
set key box opaque
