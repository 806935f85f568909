# Progress of a running grasp search.

std_msgs/Header header
uint32 total                      # grid points in the search
uint32 done                       # grid points answered or skipped so far
uint32 collisions                 # skipped: the open hand penetrates the object
uint32 errors                     # answered with an error
uint32 force_closure              # evaluated and force closure
float64 best_epsilon              # best epsilon so far (0 when none is force closure)
uint32 best_index                 # grid index of the best grasp so far
