/* Many planar runs of the slosh mass at once: the fits' compiled engine.
 *
 * The planar equation of (2.12) for K parameter sets under a forcing F = -y_T''/a
 * given at the stages of every step:
 *
 *   (1 + C^2 e^2)(e'' + 2 w g e' + dr |e'| sqrt(1 + C^2 e^2) e') + C^2 e'^2 e + w^2 (1 + alpha e^(2p-2)) e = F,
 *
 * integrated from rest with the 12-stage, 8th-order Dormand-Prince scheme at the
 * fixed step h (A, B the tableau of sloshsim/_dop853.py).  The same arithmetic as
 * PlanarBatch.run's numpy loop (sloshsim/calibrate/_batch.py), run by run.  The
 * quadratic damping dr (drag) is skipped for a run whose dr is 0: those runs are
 * the drag-free ones to the bit.
 *
 * Layout (C order): Fs (n, 12) shared or (n, 12, K) per run; eta, vel (n + 1, K).
 * A run whose |e| reaches 1 (the wall) or turns non-finite is NaN from there on.
 */
#include <math.h>
#include <stddef.h>

void sloshsim_planar_dop853(int n, int K, double h, const double *A, const double *B, const double *Fs,
                            int per_run, const double *alpha, const double *C, const double *gamma,
                            const double *omega, const double *drag, int order, double *eta, double *vel) {
    const int S = 12;
    for (int k = 0; k < K; k++) {
        const double c2 = C[k] * C[k], w2 = omega[k] * omega[k], d = 2.0 * omega[k] * gamma[k];
        const double al = alpha[k], dr = drag[k];
        const int pm1 = order - 1;
        double e = 0.0, v = 0.0, ke[12], kv[12];
        eta[k] = 0.0;
        vel[k] = 0.0;
        int i = 0;
        for (; i < n; i++) {
            for (int s = 0; s < S; s++) {
                double se = 0.0, sv = 0.0;
                for (int j = 0; j < s; j++) {
                    const double a = A[s * S + j];
                    se += a * ke[j];
                    sv += a * kv[j];
                }
                const double es = e + h * se, vs = v + h * sv;
                const double F = per_run ? Fs[((size_t)i * S + s) * K + k] : Fs[(size_t)i * S + s];
                const double e2 = es * es;
                const double sig = 1.0 + al * (pm1 == 0 ? 1.0 : (pm1 == 1 ? e2 : pow(e2, pm1)));
                const double kk = c2 * vs * vs + w2 * sig;
                ke[s] = vs;
                double acc = (F - kk * es) / (1.0 + c2 * e2) - d * vs;
                if (dr != 0.0) acc = acc - dr * fabs(vs) * sqrt(1.0 + c2 * e2) * vs;
                kv[s] = acc;
            }
            double be = 0.0, bv = 0.0;
            for (int s = 0; s < S; s++) {
                be += B[s] * ke[s];
                bv += B[s] * kv[s];
            }
            e = e + h * be;
            v = v + h * bv;
            eta[(size_t)(i + 1) * K + k] = e;
            vel[(size_t)(i + 1) * K + k] = v;
            if (!(fabs(e) < 1.0) || !isfinite(v)) {
                i++;
                break;
            }
        }
        for (; i < n; i++) {
            eta[(size_t)(i + 1) * K + k] = NAN;
            vel[(size_t)(i + 1) * K + k] = NAN;
        }
    }
}
