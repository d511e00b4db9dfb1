# Progress of a long optimizer job, published on /hesa/optimizer/progress while it runs.

std_msgs/Header header
string job_id            # unique per job
string job               # 'optimize' or 'kfold'
uint32 group             # k-fold: 1-based learning group in progress (0 for optimize)
uint32 groups            # k-fold: number of groups (0 for optimize)
uint32 iteration         # iterations done in the current optimization
uint32 iterations        # iterations planned
uint32 evaluations       # unique twin evaluations so far (whole job)
float64 best_eta_r       # best eta_r so far in the current optimization
float64 elapsed_s        # since the job started [s]
float64 remaining_s      # estimated time left [s], -1 when unknown
