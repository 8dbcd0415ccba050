"""Fig. 9: d_hat(t) from d_hat(0) = 0.2 m."""
from dhat import plot
from plotting import study_dir

plot(study_dir(), "fig9", 0.2)
