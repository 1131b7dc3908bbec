# kg_lm.py - kingen's numerical IK runtime (Levenberg-Marquardt with restarts), the same
# text in every generated Python module, pasted after the model's part, which defines
# math, fkine_jacob0, fkine_jacob0_batch, IK_DEFAULTS, the IK_* status codes and
# _IK_N _IK_ROWS _IK_POSE_ROWS _IK_POSE_SIZE _IK_PLANAR _IK_TASK_ROWS (the mask entries of
# the task rows) _IK_LO _IK_HI _IK_CLAMP _IK_WRAP _IK_REVOLUTE (joint ranges, clamped /
# wrapped / revolute joints), _IK_NSEED and _ik_closed_form (the closed-form IK whose
# solutions seed the restarts; 0 and None without one).
# The algorithm is described in kingen/ikine_num.py; it is the C runtime's (kg_lm.c).

_IK_M64 = 0xFFFFFFFFFFFFFFFF

def _ik_error_planar(T, P, w):
    """Weighted-task error e of the planar pose P (flat 3x3) against the target T, and
    E = e'We/2: e = [t* - t; theta* - theta]."""
    e = [T[2] - P[2], T[5] - P[5],
         math.atan2(T[3] * P[0] + T[4] * P[1], T[0] * P[0] + T[1] * P[1])]
    E = 0.0
    for i in range(3):
        E += w[i] * e[i] * e[i]
    return e, 0.5 * E


def _ik_error_spatial(T, P, w):
    """Weighted-task error e of the pose P (flat 4x4) against the target T, and
    E = e'We/2: e = [t* - t; angle-axis(R* R^T)]."""
    re = [T[4 * a] * P[4 * b] + T[4 * a + 1] * P[4 * b + 1] + T[4 * a + 2] * P[4 * b + 2]
          for a in range(3) for b in range(3)]
    e = [T[3] - P[3], T[7] - P[7], T[11] - P[11], 0.0, 0.0, 0.0]
    lx, ly, lz = re[7] - re[5], re[2] - re[6], re[3] - re[1]
    ln = math.sqrt(lx * lx + ly * ly + lz * lz)
    tr = re[0] + re[4] + re[8]
    if tr > -0.99:
        # f = angle / ln = arcsin(s) / 2s, s = ln / 2; below 1e-4 its series (as in C)
        f = 0.5 + ln * ln * 0.020833333333333332 if ln < 1e-4 else math.atan2(ln, tr - 1.0) / ln
        e[3], e[4], e[5] = f * lx, f * ly, f * lz
    else:  # near pi: the axis from R = c I + s [a]x + (1 - c) a a^T
        c = 0.5 * (tr - 1.0)
        th = math.atan2(ln, tr - 1.0)
        i = 0
        if re[4] > re[4 * i]:
            i = 1
        if re[8] > re[4 * i]:
            i = 2
        ax = [0.0, 0.0, 0.0]
        ax[i] = math.sqrt(max(0.0, (re[4 * i] - c) / (1.0 - c)))
        for a in range(3):
            if a != i:
                ax[a] = (re[3 * i + a] + re[3 * a + i]) / (2.0 * (1.0 - c) * ax[i])
        nrm = math.sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2])
        if ax[0] * lx + ax[1] * ly + ax[2] * lz < 0.0:
            nrm = -nrm
        e[3], e[4], e[5] = th * ax[0] / nrm, th * ax[1] / nrm, th * ax[2] / nrm
    E = 0.0
    for i in range(6):
        E += w[i] * e[i] * e[i]
    return e, 0.5 * E


_ik_error = _ik_error_planar if _IK_PLANAR else _ik_error_spatial


def _ik_weights(mask, strict=True):
    """The weights of the task rows from a mask of tx ty tz rx ry rz (planar: 6 values or
    tx ty rz); [] if the mask has the wrong length (strict) or as given (not strict)."""
    m6 = [1.0] * 6 if mask is None else [float(v) for v in mask]
    if _IK_PLANAR and len(m6) == 3:
        m6 = [m6[0], m6[1], 0.0, 0.0, 0.0, m6[2]]
    if len(m6) != 6:
        return [] if strict else m6
    return [m6[i] for i in _IK_TASK_ROWS]


def _ik_cholesky_solve(S, b, ns):
    """Solve S y = b (S: ns x ns lists, lower triangle used, overwritten); None if a pivot
    is not positive."""
    for j in range(ns):
        piv = S[j][j]
        for k in range(j):
            piv -= S[j][k] * S[j][k]
        if not piv > 0.0:
            return None
        piv = math.sqrt(piv)
        S[j][j] = piv
        for i in range(j + 1, ns):
            acc = S[i][j]
            for k in range(j):
                acc -= S[i][k] * S[j][k]
            S[i][j] = acc / piv
    y = [0.0] * ns
    for i in range(ns):
        acc = b[i]
        for k in range(i):
            acc -= S[i][k] * y[k]
        y[i] = acc / S[i][i]
    for i in range(ns - 1, -1, -1):
        acc = y[i]
        for k in range(i + 1, ns):
            acc -= S[k][i] * y[k]
        y[i] = acc / S[i][i]
    return y


def _ik_seeds(T, qr, use_limits):
    """The restart seeds (as the C's kg_lm_seeds): the closed-form solutions of T
    (invalid rows left out), each limited revolute joint moved to the admissible one of q,
    q + 2 pi, q - 2 pi nearest qr (None: zeros), ordered by distance to qr, those within
    the limits first (ties keep the closed form's order)."""
    if _ik_closed_form is None:
        return []
    qr = [0.0] * _IK_N if qr is None else qr
    keyed = []
    for row in _ik_closed_form(T):
        row = [float(v) for v in row]
        if not all(math.isfinite(v) for v in row):
            continue
        d, out = 0.0, 0
        for j in range(_IK_N):
            v, r = row[j], qr[j]
            if use_limits and _IK_CLAMP[j]:
                lo, hi = _IK_LO[j], _IK_HI[j]
                if _IK_REVOLUTE[j]:
                    up, dn = v + 6.283185307179586, v - 6.283185307179586
                    best, bd = v, (abs(v - r) if lo <= v <= hi else math.inf)
                    if lo <= up <= hi and abs(up - r) < bd:
                        best, bd = up, abs(up - r)
                    if lo <= dn <= hi and abs(dn - r) < bd:
                        best = dn
                    v = best
                if v < lo or v > hi:
                    out = 1
            row[j] = v
            d += (v - r) * (v - r)
        keyed.append((out, d, row))
    keyed.sort(key=lambda k: (k[0], k[1]))  # stable: ties keep the order
    return [row for _, _, row in keyed]


def _ik_project(qv, use_limits):
    for j in range(_IK_N):
        if use_limits and _IK_CLAMP[j]:
            qv[j] = min(max(qv[j], _IK_LO[j]), _IK_HI[j])
        if _IK_WRAP[j]:
            qv[j] = math.remainder(qv[j], 6.283185307179586)


def _ik_flat(T):
    rows = list(T)
    if len(rows) == _IK_POSE_ROWS and all(hasattr(r, "__len__") for r in rows):
        return [float(v) for r in rows for v in r]
    return [float(v) for v in rows]


def _ik_valid_target(T):
    """T (flat) a valid target: the test of every IK function (_pose_valid)."""
    return len(T) == _IK_POSE_SIZE and _pose_valid(T, _IK_POSE_ROWS)


def _ik_weights_valid(w):
    """Each task weight 0 or finite and >= _IK_WEIGHT_MIN (a denormal weight would make any
    target converge), at least one nonzero."""
    return (len(w) == _IK_ROWS and any(v != 0.0 for v in w)
            and all(v == 0.0 or (math.isfinite(v) and v >= _IK_WEIGHT_MIN) for v in w))


def _ik_tol_valid(tol):
    """tol within [_IK_TOL_MIN, _IK_TOL_MAX] (NaN is not)."""
    return _IK_TOL_MIN <= tol <= _IK_TOL_MAX


def ikine_num(T, q0=None, tol=IK_DEFAULTS["tol"], max_iter=IK_DEFAULTS["max_iter"],
              max_restarts=IK_DEFAULTS["max_restarts"], mask=None,
              use_limits=IK_DEFAULTS["use_limits"], min_norm=IK_DEFAULTS["min_norm"],
              lambda0=IK_DEFAULTS["lambda0"], seed=IK_DEFAULTS["seed"]):
    """Numerical IK: Levenberg-Marquardt on the world-frame pose error, with restarts.

    The algorithm of the generated C `<name>_ikine_num` (same steps, same restart
    sequence). T: target pose (4x4, planar 3x3; nested or flat row-major); q0: initial
    guess (None: zeros); mask: weights of tx ty tz rx ry rz (6 values; planar also tx ty
    rz), each 0 or finite >= _IK_WEIGHT_MIN; tol in [_IK_TOL_MIN, _IK_TOL_MAX]; min_norm
    in [0, 1]: minimum-norm phase for redundant arms; the defaults are IK_DEFAULTS. T must
    pass target_valid's test (_pose_valid), q0 be finite. Returns (status, q, residual,
    iterations) with status one of IK_CONVERGED, IK_ITERATION_LIMIT, IK_SINGULAR,
    IK_INVALID_INPUT (then q and the residual are NaN).
    """
    T = _ik_flat(T)
    w = _ik_weights(mask)
    q0 = None if q0 is None else [float(v) for v in q0]
    act = [i for i in range(len(w)) if w[i] > 0.0]
    valid = (_ik_valid_target(T) and _ik_weights_valid(w)
             and (q0 is None or (len(q0) == _IK_N and all(math.isfinite(v) for v in q0)))
             and _ik_tol_valid(tol) and int(max_iter) >= 1
             and int(max_restarts) >= 0 and lambda0 > 0.0 and math.isfinite(lambda0)
             and 0.0 <= min_norm <= 1.0)
    if not valid:
        return IK_INVALID_INPUT, [math.nan] * _IK_N, math.nan, 0
    max_iter, max_restarts = int(max_iter), int(max_restarts)
    rng = int(seed) & _IK_M64
    total = 0
    rbest = math.inf
    qbest = list(q0) if q0 is not None else [0.0] * _IK_N
    best_attempt, best_stalled, converged = -1, False, False
    qc, Jc, ec, Ec, rc = None, None, None, 0.0, math.inf
    seeds = None
    for attempt in range(max_restarts + 1):
        if attempt > 0 and seeds is None:
            seeds = _ik_seeds(T, q0, use_limits)
        seeded = 0 < attempt <= len(seeds or ())
        # the active set where no closed-form seed is left to try (as in C)
        hold = use_limits and not seeded and (attempt > 0 or _IK_NSEED == 0)
        if attempt == 0:
            qc = list(q0) if q0 is not None else [0.0] * _IK_N
        elif seeded:  # restarts from the closed-form solutions first
            qc = list(seeds[attempt - 1])
        else:
            qc = [0.0] * _IK_N
            for j in range(_IK_N):
                rng = (rng + 0x9E3779B97F4A7C15) & _IK_M64
                z = rng
                z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _IK_M64
                z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _IK_M64
                z ^= z >> 31
                qc[j] = _IK_LO[j] + (z >> 11) * (1.0 / 9007199254740992.0) * (_IK_HI[j] - _IK_LO[j])
        _ik_project(qc, use_limits)
        P, Jc = fkine_jacob0(qc)
        total += 1
        ec, Ec = _ik_error(T, _ik_flat(P), w)
        rc = math.sqrt(2.0 * Ec)
        Eck = Ec
        lam, nu, stalled, it = -1.0, 2.0, False, 0
        fresh, A, g, dmax = True, None, None, 0.0
        while True:
            if rc < rbest:
                rbest, best_attempt, qbest = rc, attempt, list(qc)
            if rc <= tol:
                converged = True
                break
            if it >= max_iter:
                break
            if it > 0 and it % 10 == 0:
                if Ec > 0.5 * Eck:
                    stalled = True  # less than halved in ten iterations: a local minimum
                    break
                Eck = Ec
            it += 1
            if fresh:  # the normal equations at qc, kept over rejected steps
                fresh = False
                g = [0.0] * _IK_N
                A = [[0.0] * _IK_N for _ in range(_IK_N)]
                dmax = 0.0
                for j in range(_IK_N):
                    acc = 0.0
                    for i in range(_IK_ROWS):
                        acc += w[i] * Jc[i][j] * ec[i]
                    g[j] = acc
                    for k in range(j + 1):
                        acc = 0.0
                        for i in range(_IK_ROWS):
                            acc += w[i] * Jc[i][j] * Jc[i][k]
                        A[j][k] = acc
                        A[k][j] = acc
                    if A[j][j] > dmax:
                        dmax = A[j][j]
                for j in range(_IK_N if hold else 0):
                    # active set: a joint at a limit that g pushes out is held (y_j = 0)
                    if _IK_CLAMP[j] and ((qc[j] <= _IK_LO[j] and g[j] < 0.0)
                                         or (qc[j] >= _IK_HI[j] and g[j] > 0.0)):
                        for i in range(_IK_N):
                            if i != j:
                                A[j][i] = A[i][j] = 0.0
                        g[j] = 0.0
            if lam < 0.0:
                lam = lambda0 * (dmax if dmax > 0.0 else 1.0) * (rc * rc if rc < 1.0 else 1.0)
            if lam < 1e-12 * dmax:
                lam = 1e-12 * dmax
            S = [[A[j][k] + (lam if j == k else 0.0) for k in range(_IK_N)] for j in range(_IK_N)]
            y = _ik_cholesky_solve(S, g, _IK_N)
            if y is None:
                lam *= nu
                nu *= 2.0
                continue
            qn = [qc[j] + y[j] for j in range(_IK_N)]
            dq = [0.0] * _IK_N
            clamped = False
            for j in range(_IK_N):
                if use_limits and _IK_CLAMP[j]:
                    v = min(max(qn[j], _IK_LO[j]), _IK_HI[j])
                    clamped = clamped or v != qn[j]
                    qn[j] = v
                dq[j] = qn[j] - qc[j]
                if _IK_WRAP[j]:
                    qn[j] = math.remainder(qn[j], 6.283185307179586)
            pred = 0.0
            if clamped:
                for j in range(_IK_N):
                    acc = 0.0
                    for k in range(_IK_N):
                        acc += A[j][k] * dq[k]
                    pred += dq[j] * (g[j] - 0.5 * acc)
            else:
                for j in range(_IK_N):
                    pred += y[j] * (g[j] + lam * y[j])
                pred *= 0.5
            if not pred > 1e-12 * Ec:
                stalled = True
                break
            P, Jn = fkine_jacob0(qn)
            total += 1
            en, En = _ik_error(T, _ik_flat(P), w)
            if En < Ec:
                f = 2.0 * (Ec - En) / pred - 1.0
                lam *= max(1.0 - f * f * f, 1.0 / 3.0)
                nu = 2.0
                qc, Jc, ec, Ec = qn, Jn, en, En
                rc = math.sqrt(2.0 * Ec)
                fresh = True
            else:
                lam *= nu
                nu *= 2.0
                if nu > 1e6:
                    stalled = True
                    break
        if attempt == best_attempt:
            best_stalled = stalled
        if converged:
            break
    if converged and min_norm > 0.0 and len(act) < _IK_N:
        # minimum-norm phase (as in C): a step dq = Jf^T (Jf Jf^T)^-1 (ea + k Jf q) - k q over
        # the free joints (at most 0.5 rad), Gauss-Newton corrections back to the tolerance,
        # kept if |q| did not grow, else undone with k halved; limits by an active set
        na = len(act)
        prev, gain = math.inf, min_norm
        nfeas = sum(v * v for v in qc)
        rbest, qbest = rc, list(qc)
        excursion, corrections = False, 0
        it = 0
        while it < max_iter:
            it += 1
            feasible = rc <= tol
            nq = sum(v * v for v in qc)
            undo = False
            if feasible:
                if excursion and nq > nfeas * (1.0 + 1e-12) + 1e-12:
                    undo = True
                else:
                    rbest, nfeas, qbest = rc, nq, list(qc)
                corrections = 0
            else:
                corrections += 1
                undo = corrections > 10
            if undo:
                gain *= 0.5
                excursion, corrections = False, 0
                if gain < 1e-3 * min_norm:
                    break
                qc = list(qbest)
                P, Jc = fkine_jacob0(qc)
                total += 1
                ec, Ec = _ik_error(T, _ik_flat(P), w)
                rc = math.sqrt(2.0 * Ec)
                continue
            kg = gain if feasible else 0.0
            fixed = [False] * _IK_N
            nfree = _IK_N
            y = None
            dq = [0.0] * _IK_N
            for _pass in range(_IK_N + 1):
                S = [[0.0] * na for _ in range(na)]
                b = [0.0] * na
                dmax = 0.0
                for i in range(na):
                    ri = act[i]
                    for k in range(i + 1):
                        rk = act[k]
                        dot = 0.0
                        for j in range(_IK_N):
                            if not fixed[j]:
                                dot += Jc[ri][j] * Jc[rk][j]
                        S[i][k] = math.sqrt(w[ri] * w[rk]) * dot
                    if S[i][i] > dmax:
                        dmax = S[i][i]
                    acc = 0.0
                    for j in range(_IK_N):
                        if not fixed[j]:
                            acc += Jc[ri][j] * qc[j]
                    b[i] = math.sqrt(w[ri]) * (ec[ri] + kg * acc)
                for i in range(na):
                    S[i][i] += 1e-15 * dmax
                y = _ik_cholesky_solve(S, b, na)
                if y is None or nfree < na:
                    break
                more = False
                for j in range(_IK_N):
                    if fixed[j]:
                        dq[j] = 0.0
                        continue
                    acc = -kg * qc[j]
                    for i in range(na):
                        acc += math.sqrt(w[act[i]]) * Jc[act[i]][j] * y[i]
                    dq[j] = acc
                    if use_limits and _IK_CLAMP[j] and ((qc[j] <= _IK_LO[j] and acc < 0.0)
                                                         or (qc[j] >= _IK_HI[j] and acc > 0.0)):
                        fixed[j] = True
                        nfree -= 1
                        more = True
                if not more:
                    break
            if y is None or nfree < na:
                break
            step = max(abs(v) for v in dq)
            if feasible:
                if step <= 1e-10 or (step <= 1e-6 and step >= 0.99 * prev):
                    break
                prev = step
                if step > 0.5:
                    dq = [v * (0.5 / step) for v in dq]
                excursion = True
            qc = [qc[j] + dq[j] for j in range(_IK_N)]
            _ik_project(qc, use_limits)
            P, Jc = fkine_jacob0(qc)
            total += 1
            ec, Ec = _ik_error(T, _ik_flat(P), w)
            rc = math.sqrt(2.0 * Ec)
        if rc <= tol and sum(v * v for v in qc) <= nfeas * (1.0 + 1e-12) + 1e-12:
            rbest, qbest = rc, list(qc)
        qc, rc = qbest, rbest
    if converged:
        return IK_CONVERGED, qc, rc, total
    return (IK_SINGULAR if best_stalled else IK_ITERATION_LIMIT), qbest, rbest, total


def ikine_num_batch(T, Q0=None, tol=IK_DEFAULTS["tol"], max_iter=IK_DEFAULTS["max_iter"],
                    max_restarts=IK_DEFAULTS["max_restarts"], mask=None,
                    use_limits=IK_DEFAULTS["use_limits"], min_norm=IK_DEFAULTS["min_norm"],
                    lambda0=IK_DEFAULTS["lambda0"], seed=IK_DEFAULTS["seed"]):
    """Vectorised ikine_num over M targets (numpy): the same iteration, all targets at once.

    T: (M, 4, 4) target poses (planar (M, 3, 3)); Q0: (M, DOF) initial guesses (None:
    zeros). Restarts start from the closed-form seeds as the scalar solver's do, then draw
    from numpy.random.default_rng(seed), so those differ from the scalar solver's
    sequence. Returns (status, Q, residual, iterations): arrays of shape (M,), (M, DOF),
    (M,), (M,).
    """
    import numpy

    T = numpy.asarray(T, dtype=float).reshape(-1, _IK_POSE_SIZE)
    M = T.shape[0]
    Q0 = numpy.zeros((M, _IK_N)) if Q0 is None else numpy.asarray(Q0, dtype=float).reshape(M, _IK_N)
    w = numpy.array(_ik_weights(mask, strict=False))
    act = numpy.flatnonzero(w > 0.0)
    status = numpy.full(M, IK_INVALID_INPUT)
    Q = numpy.full((M, _IK_N), numpy.nan)
    residual = numpy.full(M, numpy.nan)
    iterations = numpy.zeros(M, dtype=int)
    if (not _ik_weights_valid(list(w)) or not _ik_tol_valid(tol)
            or int(max_iter) < 1 or int(max_restarts) < 0
            or not (lambda0 > 0.0 and math.isfinite(lambda0)) or not 0.0 <= min_norm <= 1.0):
        return status, Q, residual, iterations
    valid = _pose_valid_batch(T, _IK_POSE_ROWS) & numpy.all(numpy.isfinite(Q0), axis=1)
    max_iter, max_restarts = int(max_iter), int(max_restarts)
    lo, hi = numpy.array(_IK_LO), numpy.array(_IK_HI)
    clamp = numpy.array(_IK_CLAMP, dtype=bool) & bool(use_limits)
    wrap = numpy.array(_IK_WRAP, dtype=bool)
    rng = numpy.random.default_rng(seed)

    def clip(Qv):
        return numpy.where(clamp, numpy.clip(Qv, lo, hi), Qv)

    def wrapped(Qv):
        return numpy.where(wrap, numpy.remainder(Qv + math.pi, 2 * math.pi) - math.pi, Qv)

    def evaluate(idx, Qv):
        P, J = fkine_jacob0_batch(Qv)
        P = P.reshape(len(Qv), _IK_POSE_SIZE)
        Tt = T[idx]
        e = numpy.empty((len(Qv), _IK_ROWS))
        if _IK_PLANAR:
            e[:, 0] = Tt[:, 2] - P[:, 2]
            e[:, 1] = Tt[:, 5] - P[:, 5]
            e[:, 2] = numpy.arctan2(Tt[:, 3] * P[:, 0] + Tt[:, 4] * P[:, 1],
                                    Tt[:, 0] * P[:, 0] + Tt[:, 1] * P[:, 1])
        else:
            e[:, 0:3] = Tt[:, [3, 7, 11]] - P[:, [3, 7, 11]]
            Re = Tt.reshape(-1, 4, 4)[:, :3, :3] @ numpy.swapaxes(
                P.reshape(-1, 4, 4)[:, :3, :3], 1, 2)
            lv = numpy.stack([Re[:, 2, 1] - Re[:, 1, 2], Re[:, 0, 2] - Re[:, 2, 0],
                              Re[:, 1, 0] - Re[:, 0, 1]], axis=1)
            ln = numpy.sqrt(numpy.sum(lv * lv, axis=1))
            tr = numpy.trace(Re, axis1=1, axis2=2)
            th = numpy.arctan2(ln, tr - 1.0)
            f = numpy.where(ln > 0.0, th / numpy.where(ln > 0.0, ln, 1.0), 0.5)
            e[:, 3:6] = f[:, None] * lv
            far = tr <= -0.99
            for k in numpy.flatnonzero(far):  # near pi: as the scalar solver
                e[k, 3:6] = _ik_error(list(Tt[k]), list(P[k]), [1.0] * 6)[0][3:6]
        E = 0.5 * numpy.sum(w * e * e, axis=1)
        return J, e, E

    ids = numpy.flatnonzero(valid)
    qc = numpy.zeros((M, _IK_N))
    Jc = numpy.zeros((M, _IK_ROWS, _IK_N))
    ec = numpy.zeros((M, _IK_ROWS))
    Ec = numpy.zeros(M)
    lam = numpy.full(M, -1.0)
    Eck = numpy.zeros(M)
    nu = numpy.full(M, 2.0)
    it = numpy.zeros(M, dtype=int)
    attempt = numpy.zeros(M, dtype=int)
    rbest = numpy.full(M, numpy.inf)
    qbest = numpy.where(valid[:, None], Q0, 0.0)
    best_attempt = numpy.full(M, -1)
    best_stalled = numpy.zeros(M, dtype=bool)
    converged = numpy.zeros(M, dtype=bool)
    running = valid.copy()

    seeds = {}
    hold = numpy.zeros(M, dtype=bool)  # the active set in this attempt (as the scalar solver)

    def start(idx):
        if idx.size == 0:
            return
        first = attempt[idx] == 0
        Qs = numpy.where(first[:, None], Q0[idx], rng.uniform(lo, hi, size=(idx.size, _IK_N)))
        hold[idx] = bool(use_limits) & ((_IK_NSEED == 0) | ~first)
        for r in numpy.flatnonzero(~first) if _IK_NSEED else ():
            k = idx[r]
            if k not in seeds:
                seeds[k] = _ik_seeds(T[k].tolist(), Q0[k].tolist(), use_limits)
            if attempt[k] <= len(seeds[k]):
                Qs[r] = seeds[k][attempt[k] - 1]
                hold[k] = False
        Qs = wrapped(clip(Qs))
        J, e, E = evaluate(idx, Qs)
        qc[idx], Jc[idx], ec[idx], Ec[idx], Eck[idx] = Qs, J, e, E, E
        iterations[idx] += 1
        lam[idx], nu[idx], it[idx] = -1.0, 2.0, 0

    def end_attempt(idx, stalled):
        if idx.size == 0:
            return
        mine = attempt[idx] == best_attempt[idx]
        best_stalled[idx[mine]] = stalled[mine]
        again = attempt[idx] < max_restarts
        attempt[idx[again]] += 1
        running[idx[~again]] = False
        start(idx[again])

    start(ids)
    while running.any():
        idx = numpy.flatnonzero(running)
        rc = numpy.sqrt(2.0 * Ec[idx])
        better = rc < rbest[idx]
        b = idx[better]
        rbest[b], best_attempt[b], qbest[b] = rc[better], attempt[b], qc[b]
        done = rc <= tol
        converged[idx[done]] = True
        running[idx[done]] = False
        over = ~done & (it[idx] >= max_iter)
        end_attempt(idx[over], numpy.zeros(int(over.sum()), dtype=bool))
        idx = idx[~done & ~over]
        check = (it[idx] > 0) & (it[idx] % 10 == 0)
        slow = check & (Ec[idx] > 0.5 * Eck[idx])
        end_attempt(idx[slow], numpy.ones(int(slow.sum()), dtype=bool))
        Eck[idx[check & ~slow]] = Ec[idx[check & ~slow]]
        idx = idx[~slow]
        if idx.size == 0:
            continue
        it[idx] += 1
        J, e = Jc[idx], ec[idx]
        WJ = J * w[None, :, None]
        g = numpy.einsum("mij,mi->mj", WJ, e)
        A = numpy.einsum("mij,mik->mjk", WJ, J)
        dmax = numpy.max(numpy.diagonal(A, axis1=1, axis2=2), axis=1)
        # active set: joints at a limit that g pushes out are held (as the scalar solver)
        held = clamp & hold[idx, None] & (((qc[idx] <= lo) & (g < 0.0))
                                          | ((qc[idx] >= hi) & (g > 0.0)))
        if held.any():
            off = (held[:, :, None] | held[:, None, :]) & ~numpy.eye(_IK_N, dtype=bool)
            A = numpy.where(off, 0.0, A)
            g = numpy.where(held, 0.0, g)
        first = lambda0 * numpy.where(dmax > 0.0, dmax, 1.0) * numpy.minimum(2.0 * Ec[idx], 1.0)
        lam[idx] = numpy.where(lam[idx] < 0.0, first, lam[idx])
        lam[idx] = numpy.maximum(lam[idx], 1e-12 * dmax)
        S = A + lam[idx, None, None] * numpy.eye(_IK_N)
        try:
            y = numpy.linalg.solve(S, g[..., None])[..., 0]
        except numpy.linalg.LinAlgError:
            y = numpy.array([numpy.linalg.lstsq(s, v, rcond=None)[0]
                          for s, v in zip(S, g, strict=True)])
        qn = qc[idx] + y
        qcl = clip(qn)
        clamped = numpy.any(qcl != qn, axis=1)
        dq = qcl - qc[idx]
        qn = wrapped(qcl)
        pred = numpy.where(clamped,
                           numpy.einsum("mj,mj->m", dq,
                                        g - 0.5 * numpy.einsum("mjk,mk->mj", A, dq)),
                           0.5 * numpy.einsum("mj,mj->m", y, g + lam[idx, None] * y))
        stall = ~(pred > 1e-12 * Ec[idx])
        end_attempt(idx[stall], numpy.ones(int(stall.sum()), dtype=bool))
        keep = ~stall
        idx, qn, pred = idx[keep], qn[keep], pred[keep]
        if idx.size == 0:
            continue
        Jn, en, En = evaluate(idx, qn)
        iterations[idx] += 1
        ok = En < Ec[idx]
        f = 2.0 * (Ec[idx] - En) / numpy.where(ok, pred, 1.0) - 1.0
        a = idx[ok]
        lam[a] *= numpy.maximum(1.0 - f[ok] ** 3, 1.0 / 3.0)
        nu[a] = 2.0
        qc[a], Jc[a], ec[a], Ec[a] = qn[ok], Jn[ok], en[ok], En[ok]
        r = idx[~ok]
        lam[r] *= nu[r]
        nu[r] *= 2.0
        gave_up = r[nu[r] > 1e6]
        end_attempt(gave_up, numpy.ones(gave_up.size, dtype=bool))
    rc_all = numpy.sqrt(2.0 * Ec)
    if min_norm > 0.0 and act.size < _IK_N:
        # the scalar solver's minimum-norm phase, vectorised over the converged targets
        idx = numpy.flatnonzero(converged)
        sw = numpy.sqrt(w[act])
        qfeas, rfeas = qc[idx].copy(), rc_all[idx].copy()
        nfeas = numpy.sum(qfeas * qfeas, axis=1)
        prev = numpy.full(idx.size, numpy.inf)
        gain = numpy.full(idx.size, float(min_norm))
        excursion = numpy.zeros(idx.size, dtype=bool)
        corrections = numpy.zeros(idx.size, dtype=int)
        live = numpy.ones(idx.size, dtype=bool)
        for _ in range(max_iter):
            if not live.any():
                break
            sel = numpy.flatnonzero(live)
            k = idx[sel]
            rc = numpy.sqrt(2.0 * Ec[k])
            feasible = rc <= tol
            nq = numpy.sum(qc[k] * qc[k], axis=1)
            grew = feasible & excursion[sel] & (nq > nfeas[sel] * (1.0 + 1e-12) + 1e-12)
            good = sel[feasible & ~grew]
            kept = feasible & ~grew
            qfeas[good], rfeas[good], nfeas[good] = qc[idx[good]], rc[kept], nq[kept]
            corrections[sel[feasible]] = 0
            corrections[sel[~feasible]] += 1
            undo = grew | (~feasible & (corrections[sel] > 10))
            u = sel[undo]
            gain[u] *= 0.5
            excursion[u], corrections[u] = False, 0
            dead = u[gain[u] < 1e-3 * min_norm]
            live[dead] = False
            back = u[gain[u] >= 1e-3 * min_norm]
            if back.size:
                Jn, en, En = evaluate(idx[back], qfeas[back])
                iterations[idx[back]] += 1
                qc[idx[back]], Jc[idx[back]], ec[idx[back]], Ec[idx[back]] = qfeas[back], Jn, en, En
            sel, feasible = sel[~undo], feasible[~undo]
            if sel.size == 0:
                continue
            k = idx[sel]
            kg = numpy.where(feasible, gain[sel], 0.0)
            Ja = Jc[k][:, act, :] * sw[None, :, None]
            fixed = numpy.zeros((k.size, _IK_N), dtype=bool)
            for _pass in range(_IK_N + 1):
                Jf = Ja * ~fixed[:, None, :]
                b = sw * ec[k][:, act] + kg[:, None] * numpy.einsum("mij,mj->mi", Jf, qc[k])
                S = Jf @ numpy.swapaxes(Jf, 1, 2)
                dm = numpy.max(numpy.diagonal(S, axis1=1, axis2=2), axis=1)
                S = S + (1e-15 * dm)[:, None, None] * numpy.eye(act.size)
                try:
                    y = numpy.linalg.solve(S, b[..., None])[..., 0]
                except numpy.linalg.LinAlgError:
                    y = numpy.array([numpy.linalg.lstsq(a, v, rcond=None)[0]
                                  for a, v in zip(S, b, strict=True)])
                dq = numpy.where(fixed, 0.0,
                                 numpy.einsum("mij,mi->mj", Jf, y) - kg[:, None] * qc[k])
                push = (clamp & (((qc[k] <= lo) & (dq < 0.0)) | ((qc[k] >= hi) & (dq > 0.0)))
                        & ~fixed)
                if not push.any():
                    break
                fixed |= push
            rank_ok = ((_IK_N - fixed.sum(axis=1) >= act.size)
                       & numpy.all(numpy.isfinite(dq), axis=1))
            step = numpy.max(numpy.abs(dq), axis=1)
            done = ~rank_ok | (feasible & ((step <= 1e-10)
                                           | ((step <= 1e-6) & (step >= 0.99 * prev[sel]))))
            prev[sel[feasible]] = step[feasible]
            scale = numpy.where(feasible & (step > 0.5),
                                0.5 / numpy.where(step > 0.0, step, 1.0), 1.0)
            dq = dq * scale[:, None]
            excursion[sel[feasible]] = True
            live[sel[done]] = False
            move = ~done
            k, dq = k[move], dq[move]
            if k.size == 0:
                continue
            qn = wrapped(clip(qc[k] + dq))
            Jn, en, En = evaluate(k, qn)
            iterations[k] += 1
            qc[k], Jc[k], ec[k], Ec[k] = qn, Jn, en, En
        rc = numpy.sqrt(2.0 * Ec[idx])
        nq = numpy.sum(qc[idx] * qc[idx], axis=1)
        keep = (rc <= tol) & (nq <= nfeas * (1.0 + 1e-12) + 1e-12)
        qfeas[keep], rfeas[keep] = qc[idx[keep]], rc[keep]
        qc[idx], rc_all[idx] = qfeas, rfeas
    ok = valid & converged
    status[valid] = numpy.where(best_stalled[valid], IK_SINGULAR, IK_ITERATION_LIMIT)
    status[ok] = IK_CONVERGED
    Q[valid] = qbest[valid]
    residual[valid] = rbest[valid]
    Q[ok], residual[ok] = qc[ok], rc_all[ok]
    return status, Q, residual, iterations
