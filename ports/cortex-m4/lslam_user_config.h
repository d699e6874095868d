/* A small firmware configuration of the lslam core (selected with
 * -DLSLAM_USER_CONFIG='"lslam_user_config.h"'): 16 particles x 128 landmarks, 12 active slots
 * (a 26 x 26 dense covariance per particle, 27 x 27 with the heading proposal's deviation during
 * a scan: LSLAM_DENSE_DIM), 16 observations per scan, lslam-paper left out; the runner holds 16
 * odometry samples and 2 scans. The 6-DoF filter (filter3.h): 12 landmarks in each particle's
 * dense filter (a 39 x 39 covariance, 42 x 42 with the rotation proposal's deviation:
 * LSLAM3_DENSE_DIM), 40 in its table (the bounded variant freezes the rest of the 40), 16
 * observations per scan. main.c and main3.c assert these dimensions. */
#define LSLAM_MAX_PARTICLES 16
#define LSLAM_MAX_LANDMARKS 128
#define LSLAM_MAX_ACTIVE 12
#define LSLAM_MAX_OBS 16
#define LSLAM_MAX_CANDIDATES 4
#define LSLAM_MAX_TENTATIVE 16
#define LSLAM_GRID_BUCKETS 64
#define LSLAM_WITH_PAPER 0
#define LSLAM_RUNNER_ODOM 16
#define LSLAM_RUNNER_SCANS 2
#define LSLAM_DETECT_REFERENCE 0 /* no software double: the tree detector's float angle tests */
#define LSLAM3_MAX_ACTIVE 12
#define LSLAM3_MAX_LANDMARKS 40
#define LSLAM3_MAX_OBS 16
#define LSLAM3_REVISIT_RING 256 /* the revisit registration's history: 256 scans */
#define LSLAM3_REVISIT_VOTES 64
