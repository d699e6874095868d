#!/usr/bin/env python3
"""Export the "Starry Night" dataset (UTIAS AER1513 dataset 3, dataset3.mat) to the text files
`lslam run --dataset starry-night` reads (docs/datasets.md):

    python3 -m pip install scipy        # once (a virtual environment is fine)
    python3 scripts/starry-export.py dataset3.mat DATA_ROOT/utias_aer1513/text

Writes ds3_groundtruth.txt (k t theta1 theta2 theta3 rx ry rz), ds3_imu_speeds.txt
(k t wx wy wz vx vy vz), ds3_landmarks.txt (j x y z), ds3_stereo_obs.txt (k t j ul vl ur vr, the
valid observations only) and ds3_params.txt (the camera and the noise variances).
"""
import os
import sys

import scipy.io


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    m = scipy.io.loadmat(sys.argv[1])
    out = sys.argv[2]
    os.makedirs(out, exist_ok=True)
    t = m["t"].ravel()
    th, r = m["theta_vk_i"], m["r_i_vk_i"]
    w, v = m["w_vk_vk_i"], m["v_vk_vk_i"]
    with open(os.path.join(out, "ds3_groundtruth.txt"), "w") as f:
        for k in range(len(t)):
            f.write("%d %.6f %.10g %.10g %.10g %.10g %.10g %.10g\n" % ((k + 1, t[k]) + tuple(th[:, k]) + tuple(r[:, k])))
    with open(os.path.join(out, "ds3_imu_speeds.txt"), "w") as f:
        for k in range(len(t)):
            f.write("%d %.6f %.10g %.10g %.10g %.10g %.10g %.10g\n" % ((k + 1, t[k]) + tuple(w[:, k]) + tuple(v[:, k])))
    lm = m["rho_i_pj_i"]
    with open(os.path.join(out, "ds3_landmarks.txt"), "w") as f:
        for j in range(lm.shape[1]):
            f.write("%d %.10g %.10g %.10g\n" % ((j + 1,) + tuple(lm[:, j])))
    y = m["y_k_j"]
    with open(os.path.join(out, "ds3_stereo_obs.txt"), "w") as f:
        for k in range(y.shape[1]):
            for j in range(y.shape[2]):
                if y[0, k, j] >= 0:
                    f.write("%d %.6f %d %.6f %.6f %.6f %.6f\n" % ((k + 1, t[k], j + 1) + tuple(y[:, k, j])))
    s = lambda key: float(m[key].ravel()[0])
    row = lambda a: " ".join("%.10g" % x for x in a)
    with open(os.path.join(out, "ds3_params.txt"), "w") as f:
        for key in ("fu", "fv", "cu", "cv", "b"):
            f.write("%s %.10g\n" % (key, s(key)))
        f.write("C_c_v(row-major) %s\n" % row(m["C_c_v"].ravel()))
        for key in ("rho_v_c_v", "w_var", "v_var", "y_var"):
            f.write("%s %s\n" % (key, row(m[key].ravel())))


if __name__ == "__main__":
    main()
