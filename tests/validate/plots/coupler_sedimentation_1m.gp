# Batch sedimentation at the thesis's size (coupler_sedimentation 1.0 4.0): the plot of
# coupler_sedimentation.gp on the rows of the 1 m prism.
name = "coupler_sedimentation_1m"
load "tests/validate/plots/coupler_sedimentation.gp"
