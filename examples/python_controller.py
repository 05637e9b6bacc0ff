#!/usr/bin/env python3
"""A controller written in Python, compared with BHU and N-BHU on the same human draws.

`learned` plans with the ua-DARE like BHU, but believes the human's mean step to be the
mean of the steps h(k+1) - h(k) it has observed so far in the trial (zero at the start)
and their covariance zero: it knows nothing of the human model in advance.

    PYTHONPATH=build/python /usr/bin/python3 examples/python_controller.py [TRIALS]
"""

import sys
from pathlib import Path

import numpy as np

import uampc


class Learned:
    def __init__(self, ctx):  # called before every trial: nothing learnt carries over
        self.ctx = ctx

    def plan(self, obs):
        steps = np.diff(obs.history, axis=0)
        mu = steps.mean(axis=0) if len(steps) else np.zeros(3)
        c = self.ctx
        s = uampc.ua_dare(obs.tau * obs.jacobian, obs.window(c.horizon), obs.error, c.Q, c.R, mu=mu)
        return s.u0, s.cost


def main(trials=4):
    uampc.register_controller("learned", Learned)
    config = Path(__file__).resolve().parents[1] / "configs" / "table1.yaml"
    e = uampc.load(config, {
        "controllers": {"bhu": {"kind": "ua_dare"}, "nbhu": {"kind": "ua_dare", "belief": "none"},
                        "learned": {"kind": "learned"}},
        "baseline": "nbhu", "output.per_step": False})
    r = uampc.run(e, trials=trials)
    t = r.table
    print(f"Table I, {trials} trials per point: mean cost (and the share of trials each beats N-BHU in)")
    print(f"{'traj':>4} {'Q':>6} {'q':>2} {'BHU':>12} {'N-BHU':>12} {'learned':>12}")
    for i in range(len(t["trajectory"])):
        print(f"{t['trajectory'][i]:>4} {t['Q'][i]:>6} {t['q'][i]:>2} {t['bhu'][i]:12.1f} {t['nbhu'][i]:12.1f} "
              f"{t['learned'][i]:12.1f}   wins {t['bhu_win_fraction'][i]:.2f} / {t['learned_win_fraction'][i]:.2f}")
    return r


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 4)
