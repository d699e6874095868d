"""The viewer: what a user looks at during a drive - the path, the landmarks with their covariance
ellipses, and the filter's counters - live from the LCM channels lslam live publishes, or from an
LCM event log, into a picture (PNG).

  sh scripts/view.sh --log F.lcmlog --out view.png         a recorded drive (lcm-logger of live's output)
  sh scripts/view.sh --live --out view.png [--every 2]     live: the picture redrawn every 2 s until Ctrl-C

`make viewer` first: it builds lcm-gen's Python code for ports/lcm/types (build/lcmgen-py) and the
Python environment with the lcm and matplotlib modules (build/venv) that scripts/view.sh runs this
with (any Python 3 that has both modules does: LSLAM_LCMGEN_PY=build/lcmgen-py python3 THIS).
"""
import argparse
import math
import os
import signal
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "build", "lcmgen-py"))
if os.environ.get("LSLAM_LCMGEN_PY"):
    sys.path.insert(0, os.environ["LSLAM_LCMGEN_PY"])

try:
    import lcm  # noqa: E402
    import matplotlib  # noqa: E402

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: E402
    from matplotlib.patches import Ellipse  # noqa: E402

    from lslam_msg import map_t, pose_t, status_t  # noqa: E402
except ImportError as e:
    sys.exit("lslam_view.py: %s - run `make viewer`, then `sh scripts/view.sh` (it uses build/venv and "
             "build/lcmgen-py)" % e)


class View:
    def __init__(self, pose_ch, map_ch, status_ch):
        self.channels = {pose_ch: self.on_pose, map_ch: self.on_map, status_ch: self.on_status}
        self.path = []
        self.map = None
        self.status = None
        self.bad = 0

    def handle(self, channel, data):
        fn = self.channels.get(channel)
        if fn is None:
            return
        try:
            fn(data)
        except ValueError:  # not the type (fingerprint) or malformed
            self.bad += 1

    def on_pose(self, data):
        m = pose_t.decode(data)
        w, z = m.orientation[0], m.orientation[3]
        self.path.append((m.utime, m.pos[0], m.pos[1], 2.0 * math.atan2(z, w)))

    def on_map(self, data):
        self.map = map_t.decode(data)

    def on_status(self, data):
        self.status = status_t.decode(data)

    def draw(self, out, title):
        fig, ax = plt.subplots(figsize=(9, 8))
        if self.map is not None:
            for i in range(self.map.n):
                x, y = self.map.pos[i][0], self.map.pos[i][1]
                cxx, cxy, cyy = self.map.cov[i][0], self.map.cov[i][1], self.map.cov[i][3]
                # the 2-sigma ellipse of the 2x2 covariance
                tr, det = cxx + cyy, cxx * cyy - cxy * cxy
                d = math.sqrt(max(tr * tr / 4 - det, 0.0))
                l1, l2 = tr / 2 + d, max(tr / 2 - d, 0.0)
                ang = math.degrees(0.5 * math.atan2(2 * cxy, cxx - cyy))
                ax.add_patch(Ellipse((x, y), 4 * math.sqrt(l1), 4 * math.sqrt(l2), angle=ang, fill=False,
                                     edgecolor="#d62728", linewidth=0.8))
            ax.plot([p[0] for p in self.map.pos], [p[1] for p in self.map.pos], "+", color="#d62728",
                    markersize=5, label="landmarks (heaviest particle), 2-sigma ellipses (%d)" % self.map.n)
        if self.path:
            ax.plot([p[1] for p in self.path], [p[2] for p in self.path], "-", color="#1f77b4", linewidth=1.5,
                    label="estimated path (%d poses)" % len(self.path))
            x, y, phi = self.path[-1][1], self.path[-1][2], self.path[-1][3]
            ax.arrow(x, y, 2 * math.cos(phi), 2 * math.sin(phi), color="#1f77b4", width=0.3)
        ax.set_aspect("equal", adjustable="datalim")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.grid(True, color="#e4e4e4")
        ax.legend(loc="upper left", fontsize=9)
        ax.set_title(title, fontsize=11, wrap=True)
        if self.status is not None:
            s = self.status
            lines = ["%s, %d particles, ESS %.1f, %d landmarks" % (s.filter, s.particles, s.ess, s.landmarks),
                     "step %.3f ms of %.0f ms, %d overruns" % (s.step_ms, s.period_ms, s.overruns)]
            cnt = dict(zip(s.counter_names, s.counters))
            keys = ["scans", "controls", "matched", "new_landmarks", "resamples", "rejected_inputs",
                    "numeric_faults", "runner_late", "can_refused", "lcm_malformed"]
            lines += ["%s %d" % (k, cnt[k]) for k in keys if k in cnt]
            ax.text(0.99, 0.01, "\n".join(lines), transform=ax.transAxes, ha="right", va="bottom", fontsize=8,
                    family="monospace", bbox=dict(facecolor="white", alpha=0.8, edgecolor="#999"))
        fig.tight_layout()
        fig.savefig(out, dpi=90)
        plt.close(fig)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--log", help="an LCM event log (lcm-logger of lslam live's output)")
    ap.add_argument("--live", action="store_true", help="subscribe to the channels (LCM_DEFAULT_URL or --url)")
    ap.add_argument("--url", default=None, help="LCM provider for --live")
    ap.add_argument("--out", required=True, help="the picture (PNG)")
    ap.add_argument("--every", type=float, default=2.0, help="--live: redraw every S seconds")
    ap.add_argument("--duration", type=float, default=0.0, help="--live: stop after S seconds (0: Ctrl-C)")
    ap.add_argument("--pose-channel", default="LSLAM_POSE")
    ap.add_argument("--map-channel", default="LSLAM_MAP")
    ap.add_argument("--status-channel", default="LSLAM_STATUS")
    a = ap.parse_args()
    if bool(a.log) == bool(a.live):
        ap.error("give --log FILE or --live")
    v = View(a.pose_channel, a.map_channel, a.status_channel)
    if a.log:
        try:
            log = lcm.EventLog(a.log, "r")
        except IOError as e:
            print("lslam_view.py: cannot read %s: %s" % (a.log, e), file=sys.stderr)
            return 1
        for ev in log:
            v.handle(ev.channel, ev.data)
        if not v.path:
            print("lslam_view.py: %s has no %s message" % (a.log, a.pose_channel), file=sys.stderr)
            return 1
        v.draw(a.out, "%s: %d poses, %d landmarks" % (os.path.basename(a.log), len(v.path), v.map.n if v.map else 0))
    else:
        lc = lcm.LCM(a.url) if a.url else lcm.LCM()
        for ch in v.channels:
            lc.subscribe(ch, v.handle)
        stop = []
        signal.signal(signal.SIGINT, lambda *x: stop.append(1))
        signal.signal(signal.SIGTERM, lambda *x: stop.append(1))
        t0 = last = time.time()
        while not stop and (a.duration <= 0 or time.time() - t0 < a.duration):
            lc.handle_timeout(100)
            if time.time() - last >= a.every and v.path:
                v.draw(a.out, "live: %d poses" % len(v.path))
                last = time.time()
        if v.path:
            v.draw(a.out, "live: %d poses" % len(v.path))
    print("lslam_view.py: %s (%d poses, %d landmarks, %d malformed messages)" %
          (a.out, len(v.path), v.map.n if v.map else 0, v.bad))
    return 0 if v.bad == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
