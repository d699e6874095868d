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

#include "drive3.h"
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
    drive3_t d;          /* rigid-body motion; id of an observation = its landmark's number */
    size_t refused;      /* stereo observations refused (disparity <= 0.5 px, or beyond 20 m) */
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

/* the 6-DoF filter's parameters for the dataset: the defaults with the rigid-body model, the
 * dataset's rate and speed noise, points out to 20 m, the camera's view and the real-data rule
 * (new 30, promote 3, delete after 5 misses in view) */
void starry_params(const starry_t *s, lslam3_params_t *prm);

/* the filter (6-DoF L-SLAM, exact) with n particles, the rigid-body model and the dataset's
 * noise, through drive3_run (trajectory may be NULL). 0 on success */
int starry_run(const starry_t *s, uint16_t particles, uint64_t seed, int known_association, FILE *trajectory,
               drive3_result_t *res, char *err, size_t errlen);

#endif
