/* The "Starry Night" dataset (UTIAS AER1513 dataset 3; docs/datasets.md): a sensor head with a
 * stereo camera and an IMU moved by hand over 20 point landmarks, Vicon ground truth; read from
 * its text export, the stereo pixels triangulated into body-frame points with their first-order
 * covariance, and run through the 6-DoF filter (rigid body: body velocity and rates). Host side:
 * allocates. */
#ifndef LSLAM_TOOLS_STARRY_H
#define LSLAM_TOOLS_STARRY_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "lslam/filter3.h"

/* the stereo camera: intrinsics [px], baseline [m], the vehicle-to-camera rotation C_c_v and the
 * camera's position in the vehicle frame rho_v_c_v, the pixel variances */
typedef struct {
    double fu, fv, cu, cv, b;
    double C_c_v[9];
    double rho[3];
    double y_var[4];
} starry_cam_t;

typedef struct {
    size_t n;            /* steps */
    int64_t *t_us;       /* per step */
    float (*u)[6];       /* per step: vx vy vz [m/s], wx wy wz [rad/s] (vehicle frame) */
    double (*p)[3];      /* per step: true position (Vicon) */
    double (*R)[9];      /* per step: true rotation, vehicle to world (row-major) */
    uint32_t *first;     /* per step: its observations at obs[first .. first + count) */
    uint16_t *count;
    lslam3_point_t *obs; /* triangulated points, vehicle frame; id = landmark number */
    size_t n_obs;
    size_t refused;      /* stereo observations refused (disparity <= 0.5 px, or beyond 20 m) */
    double lm[32][3];    /* true landmarks */
    size_t n_lm;
    starry_cam_t cam;
    double v_var[3], w_var[3];
} starry_t;

/* the pixels (ul, vl, ur, vr) of one stereo observation as a point in the vehicle frame with its
 * first-order covariance (packed); -1 for a disparity at or below 0.5 px */
int starry_triangulate(const starry_cam_t *cam, const double px[4], float z[3], float Q[6]);

/* read DIR/utias_aer1513/text/ds3_*.txt under the data root; 0, or -1 with err naming the file
 * and line */
int starry_read(const char *root, starry_t *s, char *err, size_t errlen);
void starry_free(starry_t *s);

typedef struct {
    double pos_err_mean, pos_err_final, rot_err_mean_deg; /* the filter's estimate vs Vicon */
    double dr_pos_err_mean, dr_rot_err_mean_deg;          /* dead reckoning vs Vicon */
    double ms_median, ms_p99, ms_max;                     /* time per step */
    size_t steps;
    uint32_t landmarks, resamples;
} starry_result_t;

/* the filter (6-DoF L-SLAM, exact) with n particles from the true start; trajectory (may be
 * NULL): TUM lines "t x y z qx qy qz qw". 0 on success */
int starry_run(const starry_t *s, uint16_t particles, uint64_t seed, int known_association, FILE *trajectory,
               starry_result_t *res, char *err, size_t errlen);

#endif
