/* kg_lm.c - kingen's numerical IK runtime: Levenberg-Marquardt with restarts.

   The same text for every model and for both precisions, included verbatim by the
   generated <name>.c and <name>_f.c (single precision) after the model's part, which
   defines:
     kg_real                    the scalar type of the file
     KG_R(x)                    a literal of kg_real (float: x##F)
     KG_SQRT KG_ATAN2 KG_FABS KG_FMAX KG_REMAINDER, KG_HUGE, KG_NAN
     KG_UNIFORM(z)              a 64-bit random integer as a kg_real uniform in [0, 1)
     KG_N KG_ROWS KG_K KG_POSE  joints, task rows, max(joints, rows), pose elements
     KG_TASK_ROW(i)             the mask entry of task row i (tx ty tz rx ry rz)
     KG_TOL_MIN KG_TOL_MAX KG_WEIGHT_MIN  the accepted range of tol and of a nonzero weight
     KG_LO KG_HI KG_CLAMP KG_WRAP  joint ranges, which joints are clamped / wrapped
     KG_REVOLUTE                which joints are revolute
     KG_MIN_NORM                1 if the minimum-norm phase exists (more than one joint)
     KG_NSEED                   rows of the closed-form IK (0: none), the first restart seeds
     kg_lm_options kg_lm_info   the option and report structures of the header
     kg_lm_fkine_jacob0(q, P, J)                  the generated pose and Jacobian
     kg_lm_closed_form(T, sol)  (if KG_NSEED) the closed-form solutions of T, invalid rows NaN
     kg_lm_error(T, P, w, e)    the pose error e of P against T; returns E = e'We/2
     kg_lm_normal(w, J, e, A, g)  A = J'WJ (lower triangle), g = J'We, structural zeros
                                skipped; returns the largest diagonal entry
     kg_lm_step(A, lam, g, y)   (A + lam I) y = g by Cholesky; returns 0 on a non-positive
                                pivot
     kg_lm_project(qc, y, use_limits, qn, dq)  qn = qc + y on the limits, dq = qn - qc;
                                returns 1 if a joint was clamped
     kg_lm_predicted(A, g, dq)  dq'(g - A dq / 2)
     kg_lm_hold(qc, A, g)       the active set: joints at a limit that g pushes out are held
     kg_lm_valid_target(T)      is T a valid target (<name>_target_valid's test: finite, a
                                rigid transform)
   Stack arrays only, no heap, no globals; every function is static. The algorithm is
   described in kingen/ikine_num.py. */

#if KG_MIN_NORM
/* Cholesky solve of S y = b for ns x ns (row stride KG_K, lower triangle, overwritten):
   0 on a non-positive pivot. */
static int kg_lm_cholesky_n(kg_real S[KG_K * KG_K], const kg_real b[KG_K], kg_real y[KG_K], int ns)
{
    int i, j, k;
    for (j = 0; j < ns; ++j) {
        kg_real piv = S[j * KG_K + j];
        for (k = 0; k < j; ++k) {
            piv -= S[j * KG_K + k] * S[j * KG_K + k];
        }
        if (!(piv > KG_R(0.0))) {
            return 0;
        }
        piv = KG_SQRT(piv);
        S[j * KG_K + j] = piv;
        for (i = j + 1; i < ns; ++i) {
            kg_real acc = S[i * KG_K + j];
            for (k = 0; k < j; ++k) {
                acc -= S[i * KG_K + k] * S[j * KG_K + k];
            }
            S[i * KG_K + j] = acc / piv;
        }
    }
    for (i = 0; i < ns; ++i) {
        kg_real acc = b[i];
        for (k = 0; k < i; ++k) {
            acc -= S[i * KG_K + k] * y[k];
        }
        y[i] = acc / S[i * KG_K + i];
    }
    for (i = ns - 1; i >= 0; --i) {
        kg_real acc = y[i];
        for (k = i + 1; k < ns; ++k) {
            acc -= S[k * KG_K + i] * y[k];
        }
        y[i] = acc / S[i * KG_K + i];
    }
    return 1;
}
#endif

#if KG_NSEED
/* The restart seeds: the closed-form solutions of T (invalid rows left out), each limited
   revolute joint moved by a turn into its limits when that brings it there (to the
   admissible one of q, q + 2 pi, q - 2 pi nearest qr), ordered by distance to qr (NULL:
   zeros), those within the limits first (ties keep the closed form's order). Returns
   their number. */
static int kg_lm_seeds(const kg_real T[KG_POSE], const kg_real *qr, int use_limits, kg_real s[KG_NSEED][KG_N])
{
    const kg_real lo[KG_N] = KG_LO;
    const kg_real hi[KG_N] = KG_HI;
    const int clamp[KG_N] = KG_CLAMP;
    const int rev[KG_N] = KG_REVOLUTE;
    kg_real sol[KG_NSEED][KG_N], key[KG_NSEED];
    int outside[KG_NSEED], left[KG_NSEED];
    int j, k, m, n = 0;
    kg_lm_closed_form(T, sol);
    for (k = 0; k < KG_NSEED; ++k) {
        kg_real d = KG_R(0.0);
        int out = 0;
        left[k] = 1;
        for (j = 0; j < KG_N && left[k]; ++j) {
            const kg_real r = qr != 0 ? qr[j] : KG_R(0.0);
            kg_real v = sol[k][j];
            if (!isfinite(v)) {
                left[k] = 0;
                break;
            }
            if (use_limits && clamp[j]) {
                if (rev[j]) {
                    /* of v, v + 2 pi and v - 2 pi, the one within the limits nearest r */
                    const kg_real up = v + KG_R(6.283185307179586), dn = v - KG_R(6.283185307179586);
                    kg_real best = v, bd = v >= lo[j] && v <= hi[j] ? KG_FABS(v - r) : KG_HUGE;
                    if (up <= hi[j] && up >= lo[j] && KG_FABS(up - r) < bd) {
                        best = up;
                        bd = KG_FABS(up - r);
                    }
                    if (dn >= lo[j] && dn <= hi[j] && KG_FABS(dn - r) < bd) {
                        best = dn;
                    }
                    v = best;
                }
                if (v < lo[j] || v > hi[j]) {
                    out = 1;
                }
            }
            sol[k][j] = v;
            d += (v - r) * (v - r);
        }
        key[k] = d;
        outside[k] = out;
        n += left[k];
    }
    /* selection in order: the smallest (outside, distance) left, the first on ties */
    for (m = 0; m < n; ++m) {
        int b = -1;
        for (k = 0; k < KG_NSEED; ++k) {
            if (left[k] && (b < 0 || outside[k] < outside[b] || (outside[k] == outside[b] && key[k] < key[b]))) {
                b = k;
            }
        }
        left[b] = 0;
        for (j = 0; j < KG_N; ++j) {
            s[m][j] = sol[b][j];
        }
    }
    return n;
}
#endif

/* Clamp q[j] to the joint range (when limits are used and the joint has them). */
static kg_real kg_lm_clamp(kg_real v, int j, int use_limits, const kg_real lo[KG_N], const kg_real hi[KG_N], const int clamp[KG_N])
{
    if (use_limits && clamp[j]) {
        if (v < lo[j]) {
            return lo[j];
        }
        if (v > hi[j]) {
            return hi[j];
        }
    }
    return v;
}

/* The pose and Jacobian at q and the error against T: returns E = e'We/2. */
static kg_real kg_lm_evaluate(const kg_real T[KG_POSE], const kg_real w[KG_ROWS], const kg_real q[KG_N], kg_real P[KG_POSE], kg_real J[KG_ROWS * KG_N], kg_real e[KG_ROWS])
{
    kg_lm_fkine_jacob0(q, P, J);
    return kg_lm_error(T, P, w, e);
}

/* The solver: o is never NULL (the caller substitutes the defaults). */
static int kg_lm_solve(const kg_real T[KG_POSE], const kg_real q0[KG_N], const kg_lm_options *opt, kg_real q[KG_N], kg_lm_info *info)
{
    const kg_real lo[KG_N] = KG_LO;
    const kg_real hi[KG_N] = KG_HI;
    const int clamp[KG_N] = KG_CLAMP;
    const int wrap[KG_N] = KG_WRAP; /* revolute without limits: kept in [-pi, pi] */
    const kg_lm_options o = *opt;
    kg_real w[KG_ROWS];
    int act[KG_ROWS];
    kg_real qc[KG_N], qn[KG_N], qbest[KG_N], dq[KG_N], g[KG_N], A[KG_N * KG_N];
    kg_real Tbuf[2][KG_POSE], Jbuf[2][KG_ROWS * KG_N], ebuf[2][KG_ROWS];
    kg_real *Tc = Tbuf[0], *Tn = Tbuf[1], *Jc = Jbuf[0], *Jn = Jbuf[1], *ec = ebuf[0], *en = ebuf[1];
#if KG_MIN_NORM
    kg_real S[KG_K * KG_K];
#endif
    kg_real y[KG_K];
    kg_real Ec = KG_R(0.0), En = KG_R(0.0), Eck = KG_R(0.0), rc = KG_HUGE, rbest = KG_HUGE;
    kg_real lam = KG_R(-1.0), nu = KG_R(2.0), amax = KG_R(0.0);
    unsigned long long rng;
    int i, j, it, attempt, total = 0, attempts = 0, nact = 0, valid, converged = 0;
    int stalled = 0, best_attempt = -1, best_stalled = 0, status, fresh = 1;
#if KG_NSEED
    kg_real seeds[KG_NSEED][KG_N];
    int nseed = -1;
#endif

    /* validate the input: the target test of every IK function, a finite q0, and options
       in range (a denormal weight or a huge tol would call any target converged) */
    valid = kg_lm_valid_target(T);
    for (j = 0; j < KG_N && q0 != 0; ++j) {
        if (!isfinite(q0[j])) {
            valid = 0;
        }
    }
    for (i = 0; i < KG_ROWS; ++i) {
        w[i] = o.mask[KG_TASK_ROW(i)];
        if (w[i] >= KG_WEIGHT_MIN && isfinite(w[i])) {
            act[nact] = i;
            ++nact;
        } else if (!(w[i] == KG_R(0.0))) {
            valid = 0; /* NaN, negative, +Inf or in (0, KG_WEIGHT_MIN) */
        }
    }
    if (nact == 0 || !(o.tol >= KG_TOL_MIN && o.tol <= KG_TOL_MAX) || o.max_iter < 1 || o.max_restarts < 0
        || !(o.lambda0 > KG_R(0.0)) || !isfinite(o.lambda0) || !(o.min_norm >= KG_R(0.0))
        || !(o.min_norm <= KG_R(1.0))) {
        valid = 0;
    }
    if (!valid) {
        for (j = 0; j < KG_N; ++j) {
            q[j] = KG_NAN;
        }
        if (info != 0) {
            info->residual = KG_NAN;
            info->iterations = 0;
            info->attempts = 0;
            info->status = KG_IK_INVALID_INPUT;
        }
        return KG_IK_INVALID_INPUT;
    }

    rng = (unsigned long long)o.seed;
    for (j = 0; j < KG_N; ++j) {
        qbest[j] = q0 != 0 ? q0[j] : KG_R(0.0);
    }
    for (attempt = 0; attempt <= o.max_restarts && !converged; ++attempt) {
        int seeded = 0, hold;
        attempts = attempt + 1;
#if KG_NSEED
        /* restarts from the closed-form solutions first, the nearest to q0 first */
        if (attempt > 0) {
            if (nseed < 0) {
                nseed = kg_lm_seeds(T, q0, o.use_limits, seeds);
            }
            seeded = attempt <= nseed;
        }
#endif
        /* start: q0, the seeds, then pseudo-random configurations within the ranges
           (splitmix64) */
        for (j = 0; j < KG_N; ++j) {
            if (attempt == 0) {
                qc[j] = q0 != 0 ? q0[j] : KG_R(0.0);
#if KG_NSEED
            } else if (seeded) {
                qc[j] = seeds[attempt - 1][j];
#endif
            } else {
                unsigned long long z = (rng += 0x9E3779B97F4A7C15ull);
                z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
                z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
                z ^= z >> 31;
                qc[j] = lo[j] + KG_UNIFORM(z) * (hi[j] - lo[j]);
            }
            qc[j] = kg_lm_clamp(qc[j], j, o.use_limits, lo, hi, clamp);
            if (wrap[j]) {
                qc[j] = KG_REMAINDER(qc[j], KG_R(6.283185307179586));
            }
        }
        Ec = kg_lm_evaluate(T, w, qc, Tc, Jc, ec);
        ++total;
        rc = KG_SQRT(KG_R(2.0) * Ec);
        Eck = Ec;
        lam = KG_R(-1.0);
        nu = KG_R(2.0);
        stalled = 0;
        fresh = 1;
        /* the active set where no closed-form seed is left to try (a first attempt pinned at
           a limit ends sooner without it, and the seeds are cheaper than sliding along it) */
        hold = o.use_limits && !seeded && (attempt > 0 || KG_NSEED == 0);
        for (it = 0;; ++it) {
            kg_real pred;
            if (rc < rbest) {
                rbest = rc;
                best_attempt = attempt;
                for (j = 0; j < KG_N; ++j) {
                    qbest[j] = qc[j];
                }
            }
            if (rc <= o.tol) {
                converged = 1;
                break;
            }
            if (it >= o.max_iter) {
                break;
            }
            if (it > 0 && it % 10 == 0) {
                if (Ec > KG_R(0.5) * Eck) {
                    stalled = 1; /* less than halved in ten iterations: a local minimum */
                    break;
                }
                Eck = Ec;
            }
            if (fresh) {
                /* normal equations A = J^T W J, g = J^T W e at qc (kept over rejected
                   steps); active set: a joint at a limit that the gradient g pushes out is
                   held (its row and column of A and its g are zeroed, so y_j = 0) */
                amax = kg_lm_normal(w, Jc, ec, A, g);
                fresh = 0;
                if (hold) {
                    kg_lm_hold(qc, A, g);
                }
            }
            if (lam < KG_R(0.0)) {
                /* first step: damping lambda0 * max diag, less near a solution (warm starts) */
                lam = o.lambda0 * (amax > KG_R(0.0) ? amax : KG_R(1.0)) * (rc < KG_R(1.0) ? rc * rc : KG_R(1.0));
            }
            if (lam < KG_R(1e-12) * amax) {
                lam = KG_R(1e-12) * amax;
            }
            /* damped step (A + lam I) y = g */
            if (!kg_lm_step(A, lam, g, y)) {
                lam *= nu;
                nu *= KG_R(2.0);
                continue;
            }
            /* predicted decrease of the Gauss-Newton model along the step: g'y - y'Ay/2,
               which is (g'y + lam y'y)/2 for the damped step itself */
            if (kg_lm_project(qc, y, o.use_limits, qn, dq)) {
                pred = kg_lm_predicted(A, g, dq);
            } else {
                kg_real acc = y[0] * (g[0] + lam * y[0]);
                for (j = 1; j < KG_N; ++j) {
                    acc += y[j] * (g[j] + lam * y[j]);
                }
                pred = KG_R(0.5) * acc;
            }
            if (!(pred > KG_R(1e-12) * Ec)) {
                stalled = 1; /* no descent left: a stationary point (or pinned at a limit) */
                break;
            }
            En = kg_lm_evaluate(T, w, qn, Tn, Jn, en);
            ++total;
            if (En < Ec) {
                const kg_real f = KG_R(2.0) * (Ec - En) / pred - KG_R(1.0);
                const kg_real shrink = KG_R(1.0) - f * f * f;
                kg_real *swap;
                lam *= shrink > KG_R(0.3333333333333333) ? shrink : KG_R(0.3333333333333333);
                nu = KG_R(2.0);
                for (j = 0; j < KG_N; ++j) {
                    qc[j] = qn[j];
                }
                swap = Jc;
                Jc = Jn;
                Jn = swap;
                swap = ec;
                ec = en;
                en = swap;
                swap = Tc;
                Tc = Tn;
                Tn = swap;
                Ec = En;
                rc = KG_SQRT(KG_R(2.0) * Ec);
                fresh = 1;
            } else {
                lam *= nu;
                nu *= KG_R(2.0);
                if (nu > KG_R(1e6)) {
                    stalled = 1; /* twenty rejections in a row */
                    break;
                }
            }
        }
        if (attempt == best_attempt) {
            best_stalled = stalled;
        }
    }
#if KG_MIN_NORM
    /* minimum-norm phase (redundant arms), from the solution: a step
       dq = Jf^T (Jf Jf^T)^-1 (ea + k Jf q) - k q over the free joints (for k = 1 the smallest
       q + dq on the linearised constraint; at most 0.5 rad), then Gauss-Newton corrections
       (k = 0) back to the tolerance; kept if |q| did not grow, else undone with k halved.
       A joint at a limit that the step would push out is held (active set). */
    if (converged && o.min_norm > KG_R(0.0) && nact < KG_N) {
        kg_real prev = KG_HUGE, gain = o.min_norm, nfeas = KG_R(0.0), b[KG_K];
        int fixed[KG_N];
        int excursion = 0, corrections = 0, chol_ok = 1, k;
        for (j = 0; j < KG_N; ++j) {
            nfeas += qc[j] * qc[j];
        }
        rbest = rc;
        for (j = 0; j < KG_N; ++j) {
            qbest[j] = qc[j];
        }
        for (it = 0; it < o.max_iter; ++it) {
            const int feasible = rc <= o.tol;
            kg_real kg, step = KG_R(0.0), nq = KG_R(0.0);
            int pass, nfree = KG_N, undo = 0;
            for (j = 0; j < KG_N; ++j) {
                nq += qc[j] * qc[j];
            }
            if (feasible) {
                if (excursion && nq > nfeas * (KG_R(1.0) + KG_R(1e-12)) + KG_R(1e-12)) {
                    undo = 1; /* |q| grew: undo the step, halve the gain */
                } else {
                    rbest = rc;
                    nfeas = nq;
                    for (j = 0; j < KG_N; ++j) {
                        qbest[j] = qc[j];
                    }
                }
                corrections = 0;
            } else if (++corrections > 10) {
                undo = 1; /* the corrections did not return to the tolerance */
            }
            if (undo) {
                gain *= KG_R(0.5);
                excursion = 0;
                corrections = 0;
                if (gain < KG_R(1e-3) * o.min_norm) {
                    break;
                }
                for (j = 0; j < KG_N; ++j) {
                    qc[j] = qbest[j];
                }
                Ec = kg_lm_evaluate(T, w, qc, Tc, Jc, ec);
                ++total;
                rc = KG_SQRT(KG_R(2.0) * Ec);
                continue;
            }
            kg = feasible ? gain : KG_R(0.0);
            for (j = 0; j < KG_N; ++j) {
                fixed[j] = 0;
            }
            for (pass = 0; pass <= KG_N; ++pass) {
                int more = 0;
                kg_real dmax = KG_R(0.0);
                for (i = 0; i < nact; ++i) {
                    const int ri = act[i];
                    kg_real acc = KG_R(0.0);
                    for (k = 0; k <= i; ++k) {
                        const int rk = act[k];
                        kg_real dot = KG_R(0.0);
                        for (j = 0; j < KG_N; ++j) {
                            if (!fixed[j]) {
                                dot += Jc[ri * KG_N + j] * Jc[rk * KG_N + j];
                            }
                        }
                        S[i * KG_K + k] = KG_SQRT(w[ri] * w[rk]) * dot;
                    }
                    if (S[i * KG_K + i] > dmax) {
                        dmax = S[i * KG_K + i];
                    }
                    for (j = 0; j < KG_N; ++j) {
                        if (!fixed[j]) {
                            acc += Jc[ri * KG_N + j] * qc[j];
                        }
                    }
                    b[i] = KG_SQRT(w[ri]) * (ec[ri] + kg * acc);
                }
                for (i = 0; i < nact; ++i) {
                    S[i * KG_K + i] += KG_R(1e-15) * dmax;
                }
                chol_ok = kg_lm_cholesky_n(S, b, y, nact);
                if (!chol_ok || nfree < nact) {
                    break;
                }
                for (j = 0; j < KG_N; ++j) {
                    kg_real acc = -kg * qc[j];
                    if (fixed[j]) {
                        dq[j] = KG_R(0.0);
                        continue;
                    }
                    for (i = 0; i < nact; ++i) {
                        acc += KG_SQRT(w[act[i]]) * Jc[act[i] * KG_N + j] * y[i];
                    }
                    dq[j] = acc;
                    if (o.use_limits && clamp[j] && ((qc[j] <= lo[j] && acc < KG_R(0.0)) || (qc[j] >= hi[j] && acc > KG_R(0.0)))) {
                        fixed[j] = 1; /* at its limit and pushed out: hold it, solve again */
                        --nfree;
                        more = 1;
                    }
                }
                if (!more) {
                    break;
                }
            }
            if (!chol_ok || nfree < nact) {
                break;
            }
            for (j = 0; j < KG_N; ++j) {
                if (KG_FABS(dq[j]) > step) {
                    step = KG_FABS(dq[j]);
                }
            }
            if (feasible) {
                if (step <= KG_R(1e-10) || (step <= KG_R(1e-6) && step >= KG_R(0.99) * prev)) {
                    break; /* no null-space component left (or only rounding noise) */
                }
                prev = step;
                if (step > KG_R(0.5)) {
                    for (j = 0; j < KG_N; ++j) {
                        dq[j] *= KG_R(0.5) / step;
                    }
                }
                excursion = 1;
            }
            for (j = 0; j < KG_N; ++j) {
                qc[j] = kg_lm_clamp(qc[j] + dq[j], j, o.use_limits, lo, hi, clamp);
                if (wrap[j]) {
                    qc[j] = KG_REMAINDER(qc[j], KG_R(6.283185307179586));
                }
            }
            Ec = kg_lm_evaluate(T, w, qc, Tc, Jc, ec);
            ++total;
            rc = KG_SQRT(KG_R(2.0) * Ec);
        }
        {
            kg_real nq = KG_R(0.0);
            for (j = 0; j < KG_N; ++j) {
                nq += qc[j] * qc[j];
            }
            if (rc <= o.tol && nq <= nfeas * (KG_R(1.0) + KG_R(1e-12)) + KG_R(1e-12)) {
                rbest = rc;
                for (j = 0; j < KG_N; ++j) {
                    qbest[j] = qc[j];
                }
            }
        }
        for (j = 0; j < KG_N; ++j) {
            qc[j] = qbest[j];
        }
        rc = rbest;
    }
#else
    (void)act;
#endif
    if (converged) {
        status = KG_IK_CONVERGED;
        for (j = 0; j < KG_N; ++j) {
            q[j] = qc[j];
        }
    } else {
        status = best_stalled ? KG_IK_SINGULAR : KG_IK_ITERATION_LIMIT;
        rc = rbest;
        for (j = 0; j < KG_N; ++j) {
            q[j] = qbest[j];
        }
    }
    if (info != 0) {
        info->residual = rc;
        info->iterations = total;
        info->attempts = attempts;
        info->status = status;
    }
    return status;
}
