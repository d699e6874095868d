#!/usr/bin/env python3
"""Lay out a data root for lslam from the datasets' original files (docs/datasets.md).

    python3 scripts/datasets.py victoria-park SRC ROOT   # SRC: aa3_dr.mat, aa3_gpsx.mat [, aa3_lsr2.mat]
    python3 scripts/datasets.py car-park      SRC ROOT   # SRC: data_set.mat [, beac_juan3.mat]
    python3 scripts/datasets.py starry-night  SRC ROOT   # SRC: dataset3.mat (or dataset3_starry_night.mat)

Each reads the MAT files its publisher distributes (MATLAB v5, read with scipy.io.loadmat) and
writes the plain-text files lslam reads under ROOT (victoria_park/, car_park/, utias_aer1513/),
every number with all its digits (repr: the text reads back to the same double). Nothing else is
needed; `lslam run --dataset NAME --data ROOT` then runs on it. Needs Python 3 and SciPy (Debian:
python3-scipy; or pip install scipy). Exits 1 with the file and what is wrong when an input is
missing or is not what the publisher's file holds.
"""
import os
import sys


def fail(msg):
    print(f"datasets.py: {msg}", file=sys.stderr)
    sys.exit(1)


def load(path, names):
    """The variables `names` of a MAT file, each as a flat list or 2-D array."""
    try:
        import scipy.io
    except ImportError:
        fail("needs SciPy: apt-get install python3-scipy, or pip install scipy")
    if not os.path.isfile(path):
        fail(f"{path}: not found")
    try:
        m = scipy.io.loadmat(path)
    except Exception as e:  # a file that is no MAT file
        fail(f"{path}: not a MATLAB file ({e})")
    missing = [n for n in names if n not in m]
    if missing:
        fail(f"{path}: has no variable {', '.join(missing)} (has {', '.join(k for k in m if not k.startswith('__'))})")
    return [m[n] for n in names]


def num(v):
    """A number as the text that reads back to it: integers plain, floats by repr."""
    if float(v).is_integer() and abs(v) < 1e15:
        return str(int(v))
    return repr(float(v))


def flat(a):
    return [x for x in a.reshape(-1)]


def write(root, rel, rows):
    path = os.path.join(root, rel)
    os.makedirs(os.path.dirname(path), exist_ok=True)
    tmp = path + ".part"
    with open(tmp, "w", encoding="ascii") as fh:
        n = 0
        for r in rows:
            fh.write(" ".join(num(x) for x in r) + "\n")
            n += 1
    os.replace(tmp, path)
    print(f"wrote {path} ({n} lines)")


def same_length(path, **cols):
    lens = {k: len(v) for k, v in cols.items()}
    if len(set(lens.values())) != 1:
        fail(f"{path}: columns of different lengths: {lens}")


def victoria_park(src, root):
    """ACFR's aa3 run: odometry (aa3_dr.mat: time [ms], speed [m/s], steering [rad]), GPS
    (aa3_gpsx.mat: timeGps [ms], Lo_m east, La_m north [m]) and, where given, the raw laser
    (aa3_lsr2.mat: LASER 7249 x 361 uint16, TLsr [ms]): the scan times, and every raw scan in the
    format the core's tree detector reads (then no reference detections are needed)."""
    p = os.path.join(src, "aa3_dr.mat")
    t, v, s = (flat(x) for x in load(p, ["time", "speed", "steering"]))
    same_length(p, time=t, speed=v, steering=s)
    write(root, "victoria_park/text_from_mat/aa3_dr.txt", zip(t, v, s))
    p = os.path.join(src, "aa3_gpsx.mat")
    t, x, y = (flat(a) for a in load(p, ["timeGps", "Lo_m", "La_m"]))
    same_length(p, timeGps=t, Lo_m=x, La_m=y)
    write(root, "victoria_park/text_from_mat/aa3_gpsx.txt", zip(t, x, y))
    p = os.path.join(src, "aa3_lsr2.mat")
    if not os.path.isfile(p):
        fail(f"{p}: not found: the scan times and the raw laser come from it (ACFR's Victoria Park files are "
             "aa3_dr.mat, aa3_gpsx.mat and aa3_lsr2.mat); the odometry and GPS are written, the root is not complete "
             "(it needs victoria_park/text_from_mat/aa3_lsr2_scan_times.txt and the raw laser or the reference "
             "detections: docs/datasets.md)")
    laser, tl = load(p, ["LASER", "TLsr"])
    tl = flat(tl)
    if laser.ndim != 2 or laser.shape[1] != 361 or laser.shape[0] != len(tl):
        fail(f"{p}: LASER must be (scans x 361) with one TLsr per scan, is {laser.shape} with {len(tl)} times")
    write(root, "victoria_park/text_from_mat/aa3_lsr2_scan_times.txt", ((k + 1, tl[k]) for k in range(len(tl))))
    write(root, "victoria_park/text_from_mat/aa3_lsr2_raw.txt",
          ([k + 1, tl[k]] + [int(b) for b in laser[k]] for k in range(len(tl))))


def car_park(src, root):
    """ACFR's Car Park run (data_set.mat): odometry (Time_VS [s], Velocity, Steering), GPS
    (TimeGPS, GPSLon east, GPSLat north [m]), the laser (TimeLaser, Laser [m], Intensity) and,
    where given, the surveyed beacons (beac_juan3.mat: estbeac 15 x 2 [m]; map evaluation only)."""
    p = os.path.join(src, "data_set.mat")
    names = ["Time_VS", "Velocity", "Steering", "TimeGPS", "GPSLon", "GPSLat", "TimeLaser", "Laser", "Intensity"]
    tv, vel, st, tg, lon, lat, tl, rng, ity = load(p, names)
    tv, vel, st, tg, lon, lat, tl = (flat(a) for a in (tv, vel, st, tg, lon, lat, tl))
    same_length(p, Time_VS=tv, Velocity=vel, Steering=st)
    same_length(p, TimeGPS=tg, GPSLon=lon, GPSLat=lat)
    if rng.shape != ity.shape or rng.ndim != 2 or rng.shape[1] != 361 or rng.shape[0] != len(tl):
        fail(f"{p}: Laser and Intensity must be (scans x 361) with one TimeLaser per scan, are {rng.shape}, "
             f"{ity.shape} with {len(tl)} times")
    write(root, "car_park/text/carpark_dr.txt", zip(tv, vel, st))
    write(root, "car_park/text/carpark_gps.txt", zip(tg, lon, lat))
    write(root, "car_park/text/carpark_laser_range_m.txt", ([tl[k]] + list(rng[k]) for k in range(len(tl))))
    write(root, "car_park/text/carpark_laser_intensity.txt", ([tl[k]] + [int(i) for i in ity[k]] for k in range(len(tl))))
    p = os.path.join(src, "beac_juan3.mat")
    if os.path.isfile(p):
        (b,) = load(p, ["estbeac"])
        if b.ndim != 2 or b.shape[1] != 2:
            fail(f"{p}: estbeac must be (beacons x 2), is {b.shape}")
        write(root, "car_park/text/carpark_beacons.txt", (list(r) for r in b))
    else:
        print(f"no {p}: the surveyed beacons are optional (without them no map error is measured)")


def starry_night(src, root):
    """Barfoot's AER1513 dataset 3: Vicon truth, IMU speeds, stereo observations, landmarks and
    the camera's parameters."""
    p = os.path.join(src, "dataset3.mat")
    if not os.path.isfile(p):
        p = os.path.join(src, "dataset3_starry_night.mat")
    names = ["theta_vk_i", "r_i_vk_i", "t", "w_vk_vk_i", "v_vk_vk_i", "rho_i_pj_i", "y_k_j", "C_c_v", "rho_v_c_v",
             "w_var", "v_var", "y_var", "fu", "fv", "cu", "cv", "b"]
    th, r, t, w, v, rho, y, ccv, rvc, wv, vv, yv, fu, fv, cu, cv, b = load(p, names)
    t = flat(t)
    K = len(t)
    for name, a in (("theta_vk_i", th), ("r_i_vk_i", r), ("w_vk_vk_i", w), ("v_vk_vk_i", v)):
        if a.shape != (3, K):
            fail(f"{p}: {name} must be 3 x {K} (one column per time), is {a.shape}")
    if rho.ndim != 2 or rho.shape[0] != 3 or y.shape != (4, K, rho.shape[1]):
        fail(f"{p}: rho_i_pj_i must be 3 x J and y_k_j 4 x {K} x J, are {rho.shape}, {y.shape}")
    d = "utias_aer1513/text/"
    write(root, d + "ds3_groundtruth.txt", ([k + 1, t[k]] + list(th[:, k]) + list(r[:, k]) for k in range(K)))
    write(root, d + "ds3_imu_speeds.txt", ([k + 1, t[k]] + list(w[:, k]) + list(v[:, k]) for k in range(K)))
    write(root, d + "ds3_landmarks.txt", ([j + 1] + list(rho[:, j]) for j in range(rho.shape[1])))
    # an observation where the pixels are valid (all -1: none)
    write(root, d + "ds3_stereo_obs.txt", ([k + 1, t[k], j + 1] + list(y[:, k, j])
                                           for k in range(K) for j in range(rho.shape[1]) if not (y[:, k, j] == -1).all()))
    path = os.path.join(root, d + "ds3_params.txt")
    with open(path + ".part", "w", encoding="ascii") as fh:
        for name, a in (("fu", fu), ("fv", fv), ("cu", cu), ("cv", cv), ("b", b)):
            fh.write(f"{name} {num(flat(a)[0])}\n")
        fh.write("C_c_v(row-major) " + " ".join(num(x) for x in ccv.reshape(-1)) + "\n")
        for name, a in (("rho_v_c_v", rvc), ("w_var", wv), ("v_var", vv), ("y_var", yv)):
            fh.write(name + " " + " ".join(num(x) for x in flat(a)) + "\n")
    os.replace(path + ".part", path)
    print(f"wrote {path}")


def main(argv):
    jobs = {"victoria-park": victoria_park, "car-park": car_park, "starry-night": starry_night}
    if len(argv) != 4 or argv[1] not in jobs:
        print(__doc__, file=sys.stderr)
        return 2
    src, root = argv[2], argv[3]
    if not os.path.isdir(src):
        fail(f"{src}: not a folder")
    jobs[argv[1]](src, root)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
