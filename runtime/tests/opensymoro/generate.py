#!/usr/bin/env python3
"""Reference values for runtime/tests/opensymoro.rs, computed by openSYMORO.

    python3 generate.py --symoro DIR [NAME ...]

DIR holds openSYMORO's packages `pysymoro` and `symoroutils` (see README.md for the files, their
commits and the Python 3 patches). For every NAME (default: every NAME.par next to this script)
the script reads NAME.par with openSYMORO's `symoroutils.parfile.readpar`, has openSYMORO build
its symbolic models, evaluates them at seeded random states and writes NAME.json next to the .par:

- DGM: `pysymoro.geometry.direct_geometric(robo, [(0, j), ...], trig_subs=True)`, the transforms
  0 -> j of every frame j = 1 .. NF;
- INM: `robo.compute_inertiamatrix()` (fixed base: `pysymoro.inertia.fixed_inertia_matrix`), the
  matrix A of the tree;
- IDM: `robo.compute_idym()` (fixed base, rigid joints: `pysymoro.nealgos.fixed_inverse_dynmodel`),
  the torques GAM of the tree joints, IA*qdd + FV*qd + FS*sign(qd) included;
- closed loops (Type = 2) also: the loop-constraint matrices of
  `pysymoro.kinematics._kinematic_loop_constraints` (what `kinematic_constraints` writes), evaluated.

openSYMORO's symbol manager records every model as a list of assignments `name = expression` in
computation order (`symo.order_list`, `symo.sydi`); each is turned into a Python function with
sympy's `lambdify` and evaluated in order, in double precision.

States of closed loops are solved here: the active joints are drawn, the passive and cut joints
follow from the loop closure `kT_i = kT_j` of every loop (cut frame i, closing frame j, k their
common root; transforms from openSYMORO's `geometry.dgm`), solved by Gauss-Newton in 40-digit
arithmetic (mpmath); velocities and accelerations from the derivatives of the same equations.
"""

import argparse
import json
import math
import os
import random
import shutil
import sys
import tempfile

SEED = 20240611
STATES = 5
HERE = os.path.dirname(os.path.abspath(__file__))


def sign(x):
    return math.copysign(1.0, x) if x != 0 else 0.0


class Assignments:
    """openSYMORO's assignments compiled in computation order."""

    def __init__(self, symo, sympy):
        self.steps = []
        for name in symo.order_list:
            expr = sympy.sympify(symo.sydi[name])
            args = sorted(expr.free_symbols, key=str)
            f = sympy.lambdify(args, expr, modules=[{'sign': sign}, 'math'])
            self.steps.append((name, args, f))

    def run(self, inputs):
        """Every assigned value; `inputs` maps the free symbols (joint variables, rates)."""
        values = dict(inputs)
        for name, args, f in self.steps:
            missing = [a for a in args if a not in values]
            if missing:
                raise KeyError(f'{name}: no value for {missing}')
            values[name] = float(f(*[values[a] for a in args]))
        return values


def frame_variable(robo, j, sympy):
    """(symbol, d(theta or r)/d(symbol)) of the joint of frame j, or (None, 0) for a fixed frame."""
    sigma = robo.sigma[j]
    if sigma == 2:
        return None, 0
    expr = sympy.sympify(robo.theta[j] if sigma == 0 else robo.r[j])
    syms = sorted(expr.free_symbols, key=str)
    if not syms:
        # a moving joint with a constant theta (r): openSYMORO moves it with QP_j, QDP_j but its
        # DGM does not; the states keep its position at 0
        return sympy.Symbol(f'j{j}'), 1
    if len(syms) != 1:
        raise ValueError(f'frame {j}: joint variable {expr} has {len(syms)} symbols')
    slope = sympy.diff(expr, syms[0])
    if not slope.is_number or abs(slope) != 1:
        raise ValueError(f'frame {j}: joint variable {expr} is not +-symbol + constant')
    return syms[0], int(slope)


def draw(rng, sigma):
    if sigma == 1:
        q = rng.uniform(0.1, 0.5)
    else:
        q = rng.uniform(-math.pi, math.pi)
    qd = rng.choice([-1, 1]) * rng.uniform(0.1, 2.0)
    qdd = rng.uniform(-3.0, 3.0)
    return q, qd, qdd


class Loops:
    """The loop-closure equations kT_i(q) - kT_j(q) = 0 of a closed-loop robot, in mpmath."""

    def __init__(self, robo, symo, sympy, geometry, variables, mp):
        self.mp = mp
        self.active = [j for j in range(1, robo.NL) if robo.mu[j] == 1 and robo.sigma[j] != 2]
        self.unknown = [j for j in range(1, robo.NJ) if robo.sigma[j] != 2 and j not in self.active]
        order = self.active + self.unknown
        self.syms = [variables[j][0] for j in order]
        self.slopes = [variables[j][1] for j in order]
        qd = [sympy.Symbol(f'qd_{s}') for s in self.syms]
        phi = []
        for i, j in robo.loop_terminals:
            k = robo.common_root(i, j)
            ti = geometry.dgm(robo, symo, k, i, fast_form=False, trig_subs=False)
            tj = geometry.dgm(robo, symo, k, j, fast_form=False, trig_subs=False)
            phi += [ti[r, c] - tj[r, c] for r in range(3) for c in range(4)]
        phi = sympy.Matrix(phi)
        jac = phi.jacobian(self.syms)
        # d/dt (Phi_q qd) = (Phi_q qd)_q qd
        bias = (jac * sympy.Matrix(qd)).jacobian(self.syms) * sympy.Matrix(qd)
        self.phi = sympy.lambdify(self.syms, phi, 'mpmath')
        self.jac = sympy.lambdify(self.syms, jac, 'mpmath')
        self.bias = sympy.lambdify(self.syms + qd, bias, 'mpmath')
        self.na = len(self.active)

    def _lsq(self, a, b):
        """The least-squares solution of a x = b (a has full column rank)."""
        mp = self.mp
        return mp.lu_solve(a.T * a, a.T * b)

    def close(self, qa, rng):
        """All joint values (active first) with the loops closed, and the residual."""
        mp = self.mp
        nu = len(self.unknown)
        for attempt in range(200):
            qu = [mp.mpf(rng.uniform(-math.pi, math.pi)) for _ in range(nu)]
            for _ in range(100):
                q = [mp.mpf(x) for x in qa] + qu
                r = mp.matrix(self.phi(*q))
                if mp.norm(r, mp.inf) < mp.mpf(10) ** -35:
                    break
                jm = mp.matrix(self.jac(*q))
                ju = jm[:, self.na:]
                dx = self._lsq(ju, -r)
                qu = [qu[i] + dx[i] for i in range(nu)]
            q = [mp.mpf(x) for x in qa] + qu
            res = mp.norm(mp.matrix(self.phi(*q)), mp.inf)
            if res < mp.mpf(10) ** -30:
                # wrap the angles to (-pi, pi]
                q = [mp.atan2(mp.sin(x), mp.cos(x)) for x in q]
                return q, float(mp.norm(mp.matrix(self.phi(*q)), mp.inf))
        raise RuntimeError('the loops do not close')

    def rates(self, q, qda, qdda):
        """qd, qdd of every joint (active first) from the active ones."""
        mp = self.mp
        jm = mp.matrix(self.jac(*q))
        ja, ju = jm[:, :self.na], jm[:, self.na:]
        qda_m = mp.matrix([mp.mpf(x) for x in qda])
        qdu = self._lsq(ju, -(ja * qda_m))
        qd = [qda_m[i] for i in range(self.na)] + [qdu[i] for i in range(len(self.unknown))]
        b = mp.matrix(self.bias(*(list(q) + qd)))
        qdda_m = mp.matrix([mp.mpf(x) for x in qdda])
        qddu = self._lsq(ju, -(ja * qdda_m) - b)
        qdd = [qdda_m[i] for i in range(self.na)] + [qddu[i] for i in range(len(self.unknown))]
        res_v = mp.norm(jm * mp.matrix(qd), mp.inf)
        res_a = mp.norm(jm * mp.matrix(qdd) + b, mp.inf)
        return qd, qdd, float(res_v), float(res_a)


def generate(name, symoro_dir, work):
    import sympy
    import mpmath
    from symoroutils import parfile, symbolmgr, tools
    from pysymoro import geometry, kinematics

    mpmath.mp.dps = 40
    par = os.path.join(HERE, f'{name}.par')
    local = os.path.join(work, f'{name}.par')
    shutil.copy(par, local)
    robo, flag = parfile.readpar(name, local)
    if robo is None or flag != tools.OK:
        raise RuntimeError(f'{par}: openSYMORO could not read it')
    closed = robo.structure == tools.CLOSED_LOOP
    nl, nj, nf = robo.NL, robo.NJ, robo.NF
    variables = {j: frame_variable(robo, j, sympy) for j in range(1, nj)}

    # openSYMORO's models
    dgm_symo = geometry.direct_geometric(robo, [(0, j) for j in range(1, nf)], trig_subs=True)
    inm_symo = robo.compute_inertiamatrix()
    idm_symo = robo.compute_idym()
    dgm_run, inm_run, idm_run = (Assignments(s, sympy) for s in (dgm_symo, inm_symo, idm_symo))
    loops = None
    if closed:
        w_symo = symbolmgr.SymbolManager(None)
        w_mats = kinematics._kinematic_loop_constraints(robo, w_symo)
        w_vars = [variables[j][0] for j in range(1, nj) if variables[j][0] is not None]
        w_fun = [sympy.lambdify(w_vars, m.tolist(), 'math') if m.shape[0] > 0 else None for m in w_mats]
        loops = Loops(robo, symbolmgr.SymbolManager(None), sympy, geometry, variables, mpmath.mp)

    rng = random.Random(f'{SEED}/{name}')
    states = []
    for _ in range(STATES):
        q, qd, qdd = {}, {}, {}
        closure = None
        if closed:
            draws = {j: draw(rng, robo.sigma[j]) for j in loops.active}
            qa = [draws[j][0] for j in loops.active]
            qfull, res_q = loops.close(qa, rng)
            qdf, qddf, res_v, res_a = loops.rates(
                qfull, [draws[j][1] for j in loops.active], [draws[j][2] for j in loops.active])
            for idx, j in enumerate(loops.active + loops.unknown):
                q[j], qd[j], qdd[j] = float(qfull[idx]), float(qdf[idx]), float(qddf[idx])
            closure = {'position': res_q, 'velocity': res_v, 'acceleration': res_a}
        else:
            for j in range(1, nj):
                if variables[j][0] is not None:
                    q[j], qd[j], qdd[j] = draw(rng, robo.sigma[j])
                    if str(variables[j][0]) == f'j{j}':
                        q[j] = 0.0
        inputs = {}
        for j in range(1, nj):
            sym, slope = variables[j]
            if sym is None:
                inputs[sympy.Symbol(f'QP{j}')] = 0.0
                inputs[sympy.Symbol(f'QDP{j}')] = 0.0
                continue
            inputs[sym] = q[j]
            # openSYMORO's QP_j, QDP_j are the rates of theta_j (r_j), not of the symbol
            inputs[sympy.Symbol(f'QP{j}')] = slope * qd[j]
            inputs[sympy.Symbol(f'QDP{j}')] = slope * qdd[j]
        dgm_v, inm_v, idm_v = dgm_run.run(inputs), inm_run.run(inputs), idm_run.run(inputs)
        dgm = []
        for j in range(1, nf):
            rows = [[dgm_v[sympy.Symbol(f'T0T{j}{r}{c}')] for c in range(1, 5)] for r in range(1, 4)]
            dgm.append(rows + [[0.0, 0.0, 0.0, 1.0]])
        inm = [[inm_v[sympy.Symbol(f'A{min(r, c)}{max(r, c)}')] for c in range(1, nl)] for r in range(1, nl)]
        idm = [idm_v[sympy.Symbol(f'GAM{j}')] for j in range(1, nl)]
        state = {
            'q': [q.get(j) for j in range(1, nj)],
            'qd': [qd.get(j) for j in range(1, nj)],
            'qdd': [qdd.get(j) for j in range(1, nj)],
            'dgm': dgm,
            'inm': inm,
            'idm': idm,
        }
        if closed:
            wq = [q[j] for j in range(1, nj) if variables[j][0] is not None]
            wm = [f(*wq) if f is not None else [] for f in w_fun]
            wm = [[[float(x) for x in row] for row in (m.tolist() if hasattr(m, 'tolist') else m)] for m in wm]
            names = ['W_a', 'W_p', 'W_ac', 'W_pc', 'W_c']
            state['loop_constraints'] = dict(zip(names, wm))
            # The velocity constraints of openSYMORO's matrices at the solved rates.
            qd_a = [qd[j] for j in robo.indx_active]
            qd_p = [qd[j] for j in robo.indx_passive]
            qd_c = [qd[j] for j in robo.indx_cut]

            def mul(m, v):
                return [sum(a * b for a, b in zip(row, v)) for row in m]
            r1 = [a + b for a, b in zip(mul(wm[0], qd_a), mul(wm[1], qd_p))]
            r2 = [a + b + c for a, b, c in zip(mul(wm[2], qd_a), mul(wm[3], qd_p), mul(wm[4], qd_c))]
            closure['openSYMORO_velocity_constraints'] = max([abs(x) for x in r1 + r2] + [0.0])
            state['closure_residuals'] = closure
            # Gamma_a = Gamma_tr,a + (dq_p/dq_a)^T Gamma_tr,p (virtual work of the tree torques)
            state['active_torque'] = active_torque(robo, loops, qfull, idm, mpmath.mp)
        states.append(state)

    out = {
        'robot': name,
        'par': f'{name}.par',
        'generator': 'openSYMORO (see README.md), driven by generate.py',
        'closed_loop': closed,
        'NL': nl - 1,
        'NJ': nj - 1,
        'NF': nf - 1,
        'ant': robo.ant[1:nf],
        'sigma': [int(s) for s in robo.sigma[1:nf]],
        'mu': [int(m) for m in robo.mu[1:nf]],
        'variable': [None if variables[j][0] is None else str(variables[j][0]) for j in range(1, nj)],
        'dvar_dq': [variables[j][1] for j in range(1, nj)],
        'states': states,
    }
    if closed:
        out['active'] = robo.indx_active
        out['passive'] = robo.indx_passive
        out['cut'] = robo.indx_cut
        out['loops'] = [list(t) for t in robo.loop_terminals]
    with open(os.path.join(HERE, f'{name}.json'), 'w') as f:
        json.dump(out, f, indent=1)
        f.write('\n')


def active_torque(robo, loops, qfull, idm, mp):
    """Gamma of the active joints of the closed loop from the tree torques and dq_u/dq_a."""
    jm = mp.matrix(loops.jac(*qfull))
    ja, ju = jm[:, :loops.na], jm[:, loops.na:]
    # dq_u/dq_a, rows in loops.unknown order, one column per active joint
    cols = [mp.lu_solve(ju.T * ju, -(ju.T * ja[:, c])) for c in range(loops.na)]
    tau = []
    for ia, a in enumerate(loops.active):
        t = mp.mpf(idm[a - 1])
        for iu, u in enumerate(loops.unknown):
            if u < robo.NL:  # a passive tree joint (cut joints carry no torque)
                t += cols[ia][iu] * mp.mpf(idm[u - 1])
        tau.append(float(t))
    return tau


def main():
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--symoro', required=True, help='folder holding pysymoro/ and symoroutils/')
    ap.add_argument('names', nargs='*')
    args = ap.parse_args()
    sys.path.insert(0, os.path.abspath(args.symoro))
    names = args.names or sorted(f[:-4] for f in os.listdir(HERE) if f.endswith('.par'))
    with tempfile.TemporaryDirectory() as work:
        # openSYMORO writes its model files under ~/symoro-robots and next to the .par
        os.environ['HOME'] = work
        for name in names:
            generate(name, args.symoro, work)
            print(f'{name}.json')


if __name__ == '__main__':
    main()
