"""Fig. 8: d_hat(t) from d_hat(0) = 0.7 m."""
from dhat import plot
from plotting import study_dir

plot(study_dir(), "fig8", 0.7)
