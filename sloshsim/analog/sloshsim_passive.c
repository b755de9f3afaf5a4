// sloshsim's passive physics as a MuJoCo engine plugin ("sloshsim.passive").
//
// The same computation as sloshsim/analog/_handler.py (the readable reference,
// docs/analog.md §2-§3), in C: per slosh mass the radial and correction springs,
// the viscous and quadratic damping on its relative velocity and its paraboloid
// as an exact bilateral constraint; per prescribed coordinate a drive row that
// makes it follow its motion at the stage time; the multipliers from
// (G M^-1 G') lam = b - G M^-1 f with MuJoCo's own factorized mass matrix
// (mj_solveM), recomputed bias (mj_rne) and every applied force; Baumgarte's
// correction along the rise joints with the drives kept exact.
//
// Configuration: the plugin instance's attributes, whitespace-separated numbers, per record
// its fields in the order of its struct below.  sloshsim/analog/_config.py writes them from
// dataclasses of the same names with the same fields in the same order (tests/test_analog.py
// holds the declarations equal); config_from_model is the one place that reads them.
//   masses   a MassConfig per slosh mass
//   drives   a DriveConfig per prescribed coordinate
//   motions  a MotionConfig per drive: the default motions, copied into the instance's
//            plugin state at reset
//   beta     Baumgarte rate, 1/s
//   blocks   rows that couple, by block: a count, then that many rows, repeated
//   output   userdata address where the k multipliers are written (-1: none)
//   tables   the piecewise motions' polynomials (sloshsim: PiecewiseTable.numbers), one table
//            after another; a piecewise MotionConfig names where its x, xdot, xddot start
// Rows: the masses' paraboloid rows first (0 .. nmass-1), then the drives'.
//
// The plugin state (a MotionConfig per drive) holds each drive's motion, so that the
// simulations of a batch sharing one model can each follow their own.

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mjplugin.h>
#include <mujoco/mujoco.h>

// How a drive's prescribed coordinate x(t) is generated (sloshsim: MotionKind).
typedef enum { MOTION_STILL = 0, MOTION_HARMONIC = 1, MOTION_CHIRP = 2, MOTION_PIECEWISE = 3 } MotionKind;

// One slosh mass (sloshsim: MassConfig).
typedef struct {
  int qposadr;        // qpos address of the mass's x joint (y and z follow)
  int dofadr;         // dof address of its x joint (y and z follow)
  int row;            // its paraboloid row
  double curvature;   // kappa = C/2a, 1/m
  double spring;      // k_s of the radial spring k_s r^(2p-1), N/m^(2p-1)
  int exponent;       // p - 1
  double correction;  // k_c = m(w^2 - gC/a) of the linear correction spring, N/m
  double damping;     // c of the damping -c v_rel, N s/m
  double drag;        // c_d = m delta/a of the quadratic damping -c_d |v_rel| v_rel, kg/m
} MassConfig;
#define MASS_FIELDS 9

// One prescribed coordinate (sloshsim: DriveConfig).
typedef struct {
  int qposadr;  // qpos address of the joint
  int dofadr;   // dof address of the joint
  int row;      // its drive row
} DriveConfig;
#define DRIVE_FIELDS 3

// One drive's motion, in the plugin state (sloshsim: MotionConfig): still; harmonic
// x0 cos(Omega t); chirp, the linear sweep from frequency to end_frequency over sweep_time,
// then the end frequency held, the corner rounded over tau = min(2pi/end_frequency, T);
// piecewise, three tables x, xdot, xddot of the instance's tables from index `table`.
typedef struct {
  MotionKind kind;
  double amplitude;      // x0, m or rad
  double frequency;      // Omega of a harmonic, the start frequency of a chirp, rad/s
  double end_frequency;  // a chirp's end frequency, rad/s
  double sweep_time;     // a chirp's sweep time T, s
  int table;             // a piecewise motion's first table in `tables` (-1 otherwise)
} MotionConfig;
#define MOTION_FIELDS 6

// The whole configuration of one instance (sloshsim: PassiveConfig).
typedef struct {
  int nmass, ndrive;
  MassConfig* masses;
  DriveConfig* drives;
  double beta;
  int nblock, maxblock;
  int *bstart, *brows;  // block b is rows brows[bstart[b] .. bstart[b+1]-1]
  int output;
  int ntables;
  double* tables;  // the piecewise motions' tables, as given
} SloshConfig;

typedef struct {
  SloshConfig cfg;
  int k, nv, nrow;
  // work buffers
  double *R, *Y, *GY, *bias, *b, *stab, *lam, *extra, *work, *A, *rhs;
  int *piv;
} Slosh;

// Whitespace-separated numbers of attribute `name`; returns their count (0 if absent).
static int parse(const mjModel* m, int instance, const char* name, double** out) {
  const char* text = mj_getPluginConfig(m, instance, name);
  *out = NULL;
  if (!text || !*text) return 0;
  int cap = 16, n = 0;
  double* v = (double*)malloc(cap * sizeof(double));
  const char* p = text;
  char* end;
  for (;;) {
    double x = strtod(p, &end);
    if (end == p) break;
    if (n == cap) {
      cap *= 2;
      v = (double*)realloc(v, cap * sizeof(double));
    }
    v[n++] = x;
    p = end;
  }
  *out = v;
  return n;
}

// The next number of a record: the fields are read one by one, in their struct's order.
static double take(const double** p) { return *(*p)++; }

static MassConfig read_mass(const double** p) {
  MassConfig c;
  c.qposadr = (int)take(p);
  c.dofadr = (int)take(p);
  c.row = (int)take(p);
  c.curvature = take(p);
  c.spring = take(p);
  c.exponent = (int)take(p);
  c.correction = take(p);
  c.damping = take(p);
  c.drag = take(p);
  return c;
}

static DriveConfig read_drive(const double** p) {
  DriveConfig c;
  c.qposadr = (int)take(p);
  c.dofadr = (int)take(p);
  c.row = (int)take(p);
  return c;
}

static MotionConfig read_motion(const double* state) {
  const double* p = state;
  MotionConfig c;
  c.kind = (MotionKind)(int)take(&p);
  c.amplitude = take(&p);
  c.frequency = take(&p);
  c.end_frequency = take(&p);
  c.sweep_time = take(&p);
  c.table = (int)take(&p);
  return c;
}

static void config_free(SloshConfig* c) {
  free(c->masses); free(c->drives); free(c->bstart); free(c->brows); free(c->tables);
  memset(c, 0, sizeof(*c));
}

// Read and check the instance's attributes into `c`; 0 on success, -1 (with a warning) if bad.
static int config_from_model(const mjModel* m, int instance, SloshConfig* c) {
  double *masses, *drives, *beta, *blocks, *output;
  int nm = parse(m, instance, "masses", &masses);
  int nd = parse(m, instance, "drives", &drives);
  int nb = parse(m, instance, "beta", &beta);
  int nk = parse(m, instance, "blocks", &blocks);
  int no = parse(m, instance, "output", &output);
  int ok = -1;
  memset(c, 0, sizeof(*c));
  c->ntables = parse(m, instance, "tables", &c->tables);
  if (nm <= 0 || nm % MASS_FIELDS || nd % DRIVE_FIELDS || nb != 1 || nk <= 0) {
    mju_warning("sloshsim.passive: bad configuration (masses %d, drives %d, beta %d, blocks %d numbers)",
                nm, nd, nb, nk);
    goto done;
  }
  const int N = nm / MASS_FIELDS, D = nd / DRIVE_FIELDS, k = N + D;
  c->nmass = N;
  c->ndrive = D;
  c->beta = beta[0];
  c->output = no == 1 ? (int)output[0] : -1;
  if (c->output >= 0 && c->output + k > m->nuserdata) {
    mju_warning("sloshsim.passive: output needs %d userdata slots from %d (the model has %d)", k,
                c->output, (int)m->nuserdata);
    goto done;
  }
  c->masses = (MassConfig*)malloc(N * sizeof(MassConfig));
  const double* p = masses;
  for (int n = 0; n < N; n++) {
    const MassConfig mc = c->masses[n] = read_mass(&p);
    if (mc.row != n || mc.dofadr < 0 || mc.dofadr + 2 >= m->nv || mc.qposadr < 0 || mc.qposadr + 2 >= m->nq) {
      mju_warning("sloshsim.passive: mass %d has bad addresses or row", n);
      goto done;
    }
  }
  c->drives = (DriveConfig*)malloc((D ? D : 1) * sizeof(DriveConfig));
  p = drives;
  for (int j = 0; j < D; j++) {
    const DriveConfig dc = c->drives[j] = read_drive(&p);
    if (dc.row != N + j || dc.dofadr < 0 || dc.dofadr >= m->nv || dc.qposadr < 0 || dc.qposadr >= m->nq) {
      mju_warning("sloshsim.passive: drive %d has bad addresses or row", j);
      goto done;
    }
  }
  // blocks: count, rows..., repeated
  c->bstart = (int*)malloc((k + 1) * sizeof(int));
  c->brows = (int*)malloc(k * sizeof(int));
  int pos = 0, used = 0;
  while (pos < nk) {
    int count = (int)blocks[pos++];
    if (count <= 0 || pos + count > nk || used + count > k) {
      mju_warning("sloshsim.passive: bad block list");
      goto done;
    }
    c->bstart[c->nblock++] = used;
    for (int i = 0; i < count; i++) c->brows[used++] = (int)blocks[pos++];
    if (count > c->maxblock) c->maxblock = count;
  }
  c->bstart[c->nblock] = used;
  if (used != k) {
    mju_warning("sloshsim.passive: blocks cover %d of %d rows", used, k);
    goto done;
  }
  ok = 0;
done:
  if (ok) config_free(c);
  free(masses); free(drives); free(beta); free(blocks); free(output);
  return ok;
}

static void slosh_free(Slosh* s) {
  if (!s) return;
  config_free(&s->cfg);
  void* ptrs[] = {s->R, s->Y, s->GY, s->bias, s->b, s->stab, s->lam, s->extra, s->work, s->A, s->rhs, s->piv};
  for (size_t i = 0; i < sizeof(ptrs) / sizeof(ptrs[0]); i++) free(ptrs[i]);
  free(s);
}

static Slosh* slosh_create(const mjModel* m, int instance) {
  Slosh* s = (Slosh*)calloc(1, sizeof(Slosh));
  if (config_from_model(m, instance, &s->cfg)) {
    free(s);
    return NULL;
  }
  const SloshConfig* c = &s->cfg;
  const int N = c->nmass, nv = m->nv;
  const int k = s->k = c->nmass + c->ndrive;
  s->nv = nv;
  s->nrow = k + N + 1;
  s->R = calloc((size_t)s->nrow * nv, sizeof(double));
  s->Y = calloc((size_t)s->nrow * nv, sizeof(double));
  s->GY = calloc((size_t)k * s->nrow, sizeof(double));
  s->bias = calloc(nv, sizeof(double));
  s->b = calloc(k, sizeof(double)); s->stab = calloc(k, sizeof(double));
  s->lam = calloc(k, sizeof(double)); s->extra = calloc(k, sizeof(double));
  s->work = calloc(3 * N, sizeof(double));
  s->A = calloc((size_t)c->maxblock * c->maxblock, sizeof(double));
  s->rhs = calloc(c->maxblock, sizeof(double));
  s->piv = calloc(c->maxblock, sizeof(int));
  // Constant rows: e_z of each mass (rows k .. k+N-1).
  for (int n = 0; n < N; n++) s->R[(size_t)(k + n) * nv + c->masses[n].dofadr + 2] = 1.0;
  return s;
}

// The numbers of the table at tables[at] (closed, before, after, n, ncoef, n+1 breaks, n*ncoef
// coefficients), or 0 if it does not fit in the `ntables` given.
static int table_size(const double* tables, int ntables, int at) {
  if (at < 0 || at + 5 > ntables) return 0;
  const double n = tables[at + 3], nc = tables[at + 4];
  if (!(n >= 1.0 && nc >= 1.0 && n < 1e8 && nc < 1e3)) return 0;
  const long size = 5 + (long)n + 1 + (long)n * (long)nc;
  return at + size <= ntables ? (int)size : 0;
}

// A piecewise polynomial at t (sloshsim: PiecewiseTable.__call__, to the bit).
static double table_eval(const double* tab, double t) {
  const int n = (int)tab[3], nc = (int)tab[4];
  const double* x = tab + 5;
  const double* c = x + n + 1;
  if (tab[0] != 0.0) {  // closed: the pieces hold at the ends
    if (t < x[0]) return tab[1];
    if (t > x[n]) return tab[2];
  } else {
    if (t <= x[0]) return tab[1];
    if (t >= x[n]) return tab[2];
  }
  int lo = 0, hi = n + 1;  // bisect_right: the first break beyond t
  while (lo < hi) {
    const int mid = (lo + hi) / 2;
    if (t < x[mid]) hi = mid; else lo = mid + 1;
  }
  int i = lo - 1;
  if (i < 0) i = 0;
  if (i > n - 1) i = n - 1;
  const double u = t - x[i];
  const double* ci = c + (size_t)i * nc;
  double acc = 0.0;
  for (int j = 0; j < nc; j++) acc = acc * u + ci[j];
  return acc;
}

// x, xdot, xddot of a motion at time t (NaN for a piecewise motion whose tables are not there).
static void motion(const SloshConfig* cfg, const MotionConfig* mc, double t, double* x, double* v, double* a) {
  if (mc->kind == MOTION_PIECEWISE) {
    const int s0 = table_size(cfg->tables, cfg->ntables, mc->table);
    const int s1 = s0 ? table_size(cfg->tables, cfg->ntables, mc->table + s0) : 0;
    const int s2 = s1 ? table_size(cfg->tables, cfg->ntables, mc->table + s0 + s1) : 0;
    if (!s2) { *x = *v = *a = NAN; return; }
    const double* tab = cfg->tables + mc->table;
    *x = table_eval(tab, t); *v = table_eval(tab + s0, t); *a = table_eval(tab + s0 + s1, t);
  } else if (mc->kind == MOTION_HARMONIC) {  // x0 cos(Omega t)
    double x0 = mc->amplitude, W = mc->frequency, c = cos(W * t), s = sin(W * t);
    *x = x0 * c; *v = -x0 * W * s; *a = -x0 * W * W * c;
  } else if (mc->kind == MOTION_CHIRP) {  // as sloshsim.Chirp.motion
    double x0 = mc->amplitude, w0 = mc->frequency, w1e = mc->end_frequency, T = mc->sweep_time;
    double r = (w1e - w0) / T;
    double tau = 2.0 * M_PI / w1e < T ? 2.0 * M_PI / w1e : T;
    double t1 = T - 0.5 * tau, w, dw, ph;
    if (t <= t1) {
      w = w0 + r * t; dw = r; ph = w0 * t + 0.5 * r * t * t;
    } else {
      double w1 = w0 + r * t1, ph1 = w0 * t1 + 0.5 * r * t1 * t1, s = t - t1;
      if (s >= tau) {
        w = w1e; dw = 0.0; ph = ph1 + w1 * tau + r * tau * tau / 3.0 + w * (s - tau);
      } else {
        w = w1 + r * (s - 0.5 * s * s / tau); dw = r * (1.0 - s / tau);
        ph = ph1 + w1 * s + r * (0.5 * s * s - s * s * s / (6.0 * tau));
      }
    }
    double c = cos(ph), sn = sin(ph);
    *x = x0 * c; *v = -x0 * w * sn; *a = -x0 * (w * w * c + dw * sn);
  } else {
    *x = 0.0; *v = 0.0; *a = 0.0;
  }
}

// Solve the n x n system A x = r in place (r becomes x) by Gaussian elimination with partial pivoting.
static void solve_small(int n, double* A, double* r, int* piv) {
  for (int c = 0; c < n; c++) {
    int best = c;
    for (int i = c + 1; i < n; i++)
      if (fabs(A[i * n + c]) > fabs(A[best * n + c])) best = i;
    piv[c] = best;
    if (best != c) {
      for (int j = 0; j < n; j++) { double t = A[c * n + j]; A[c * n + j] = A[best * n + j]; A[best * n + j] = t; }
      double t = r[c]; r[c] = r[best]; r[best] = t;
    }
    for (int i = c + 1; i < n; i++) {
      double f = A[i * n + c] / A[c * n + c];
      if (f == 0.0) continue;
      for (int j = c; j < n; j++) A[i * n + j] -= f * A[c * n + j];
      r[i] -= f * r[c];
    }
  }
  for (int i = n - 1; i >= 0; i--) {
    double acc = r[i];
    for (int j = i + 1; j < n; j++) acc -= A[i * n + j] * r[j];
    r[i] = acc / A[i * n + i];
  }
}

static void slosh_compute(const mjModel* m, mjData* d, Slosh* s, const double* state) {
  const SloshConfig* c = &s->cfg;
  const int N = c->nmass, D = c->ndrive, k = s->k, nv = s->nv, nrow = s->nrow;
  const double beta = c->beta, b2 = beta * beta;
  double* qfrc = d->qfrc_passive;
  double* R = s->R;
  // Zero the G rows (their nonzeros move with the state) and set them.
  memset(R, 0, (size_t)k * nv * sizeof(double));
  for (int n = 0; n < N; n++) {
    const MassConfig* mc = c->masses + n;
    const int q = mc->qposadr, v = mc->dofadr, row = mc->row;
    const double x = d->qpos[q], y = d->qpos[q + 1], z = d->qpos[q + 2];
    const double vx = d->qvel[v], vy = d->qvel[v + 1], vz = d->qvel[v + 2];
    const double r2 = x * x + y * y, kap = mc->curvature;
    // Radial spring k_s r^(2p-1) plus the linear correction spring m(w^2 - gC/a), both
    // horizontal toward the axis; damping -c v_rel on all three relative velocities, and the
    // drag -c_d |v_rel| v_rel with it: c + c_d |v_rel| (skipped when c_d = 0).
    const double sp = mc->correction + (mc->exponent ? mc->spring * pow(r2, mc->exponent) : mc->spring);
    double cv = mc->damping;
    if (mc->drag != 0.0) cv += mc->drag * sqrt(vx * vx + vy * vy + vz * vz);
    qfrc[v] -= sp * x + cv * vx;
    qfrc[v + 1] -= sp * y + cv * vy;
    qfrc[v + 2] -= cv * vz;
    const double gx = -2.0 * kap * x, gy = -2.0 * kap * y;
    R[(size_t)row * nv + v] = gx;
    R[(size_t)row * nv + v + 1] = gy;
    R[(size_t)row * nv + v + 2] = 1.0;
    s->work[3 * n] = gx;
    s->work[3 * n + 1] = gy;
    const double phi = z - kap * r2, phid = vz + gx * vx + gy * vy;
    s->b[row] = 2.0 * kap * (vx * vx + vy * vy);
    s->stab[row] = -2.0 * beta * phid - b2 * phi;
  }
  for (int j = 0; j < D; j++) {
    const DriveConfig* dc = c->drives + j;
    const MotionConfig mo = read_motion(state + MOTION_FIELDS * j);
    double xT, vT, aT;
    motion(c, &mo, d->time, &xT, &vT, &aT);
    const int row = dc->row;
    R[(size_t)row * nv + dc->dofadr] = 1.0;
    s->b[row] = aT - 2.0 * beta * (d->qvel[dc->dofadr] - vT) - b2 * (d->qpos[dc->qposadr] - xT);
    s->stab[row] = 0.0;
  }
  // f = passive + applied (+ actuator, + Cartesian) - bias; qfrc_bias is stale here.
  double* f = R + (size_t)(k + N) * nv;
  mj_rne(m, d, 0, s->bias);
  for (int i = 0; i < nv; i++) f[i] = qfrc[i] - s->bias[i] + d->qfrc_applied[i];
  if (m->nu) {
    // Actuator forces come after the passive stage; compute them now (idempotent).
    mj_fwdActuation(m, d);
    for (int i = 0; i < nv; i++) f[i] += d->qfrc_actuator[i];
  }
  for (int body = 1; body < m->nbody; body++) {
    const double* xf = d->xfrc_applied + 6 * body;
    if (xf[0] || xf[1] || xf[2] || xf[3] || xf[4] || xf[5])
      mj_applyFT(m, d, xf, xf + 3, d->xipos + 3 * body, body, f);
  }
  mj_solveM(m, d, s->Y, R, nrow);
  // GY = G Y' from G's few nonzeros: (gx, gy, 1) on a mass's dofs, 1 on a drive's.
  for (int i = 0; i < k; i++) {
    double* out = s->GY + (size_t)i * nrow;
    if (i < N) {
      const int v = c->masses[i].dofadr;
      const double gx = s->work[3 * i], gy = s->work[3 * i + 1];
      for (int j = 0; j < nrow; j++) {
        const double* yj = s->Y + (size_t)j * nv;
        out[j] = gx * yj[v] + gy * yj[v + 1] + yj[v + 2];
      }
    } else {
      const int v = c->drives[i - N].dofadr;
      for (int j = 0; j < nrow; j++) out[j] = s->Y[(size_t)j * nv + v];
    }
  }
  // Per block: the multipliers, then the Baumgarte unknowns (s along e_z for paraboloid
  // rows, a drive adjustment for drive rows) with the drives kept exact.
  for (int blk = 0; blk < c->nblock; blk++) {
    const int* rows = c->brows + c->bstart[blk];
    const int n = c->bstart[blk + 1] - c->bstart[blk];
    for (int a = 0; a < n; a++) {
      const double* g = s->GY + (size_t)rows[a] * nrow;
      for (int col = 0; col < n; col++) s->A[a * n + col] = g[rows[col]];
      s->rhs[a] = s->b[rows[a]] - g[nrow - 1];
    }
    solve_small(n, s->A, s->rhs, s->piv);
    for (int a = 0; a < n; a++) s->lam[rows[a]] = s->rhs[a];
    for (int a = 0; a < n; a++) {
      const double* g = s->GY + (size_t)rows[a] * nrow;
      for (int col = 0; col < n; col++) {
        const int r = rows[col];
        s->A[a * n + col] = g[r < N ? k + r : r];
      }
      s->rhs[a] = s->stab[rows[a]];
    }
    solve_small(n, s->A, s->rhs, s->piv);
    for (int a = 0; a < n; a++) s->extra[rows[a]] = s->rhs[a];
  }
  for (int n = 0; n < N; n++) {
    const int v = c->masses[n].dofadr, row = c->masses[n].row;
    const double l = s->lam[row];
    qfrc[v] += l * s->work[3 * n];
    qfrc[v + 1] += l * s->work[3 * n + 1];
    qfrc[v + 2] += l + s->extra[row];
  }
  for (int j = 0; j < D; j++) {
    const int row = c->drives[j].row;
    s->lam[row] += s->extra[row];
    qfrc[c->drives[j].dofadr] += s->lam[row];
  }
  if (c->output >= 0)
    for (int i = 0; i < k; i++) d->userdata[c->output + i] = s->lam[i];
}

static int slosh_nstate(const mjModel* m, int instance) {
  double* drives;
  int nd = parse(m, instance, "drives", &drives);
  free(drives);
  return MOTION_FIELDS * (nd / DRIVE_FIELDS);
}

static void slosh_reset(const mjModel* m, mjtNum* plugin_state, void* plugin_data, int instance) {
  double* motions;
  int n = parse(m, instance, "motions", &motions);
  int want = m->plugin_statenum[instance];
  for (int i = 0; i < want; i++) plugin_state[i] = i < n ? motions[i] : 0.0;
  free(motions);
}

static int slosh_init(const mjModel* m, mjData* d, int instance) {
  Slosh* s = slosh_create(m, instance);
  if (!s) return -1;
  d->plugin_data[instance] = (uintptr_t)s;
  return 0;
}

static void slosh_destroy(mjData* d, int instance) {
  slosh_free((Slosh*)d->plugin_data[instance]);
  d->plugin_data[instance] = 0;
}

static void slosh_copy(mjData* dest, const mjModel* m, const mjData* src, int instance) {
  (void)src;
  slosh_free((Slosh*)dest->plugin_data[instance]);
  dest->plugin_data[instance] = (uintptr_t)slosh_create(m, instance);
}

static void slosh_plugin_compute(const mjModel* m, mjData* d, int instance, int capability_bit) {
  (void)capability_bit;
  Slosh* s = (Slosh*)d->plugin_data[instance];
  if (!s) return;
  slosh_compute(m, d, s, d->plugin_state + m->plugin_stateadr[instance]);
}

// A run sampled at t_eval without Python between the samples (sloshsim: MultiSimulation.run_all).
// The same loop as the Python one, step for step: each interval gap between samples is
// covered by nstep = max(1, ceil(gap/dt_max (1 - 1e-12))) equal steps of gap/nstep, the time
// is set to the sample's exactly, then mj_forward gives the sampled state's sensors and
// multipliers, the state is checked (MuJoCo's bad-acceleration warnings beyond `badqacc`, a
// non-finite qpos or qvel, a slosh mass beyond its wall: x^2 + y^2 > wall_r2 at qpos
// wall_adr) and qpos, qvel, sensordata and userdata[lam_adr .. lam_adr+nlam-1] are copied
// out, and the position (xpos) and orientation (xmat) of each of the nbody bodies `bodies`
// (a tank on a vehicle: its pose).  Returns the number of good samples; *reason: 0 none,
// 1 bad acceleration, 2 non-finite state, 3 a wall (*which: its index).  m->opt.timestep is
// restored to dt_max.
int sloshsim_run(mjModel* m, mjData* d, int n, const double* t_eval, double dt_max, int badqacc, int nwall,
                 const int* wall_adr, const double* wall_r2, int lam_adr, int nlam, double* out_qpos,
                 double* out_qvel, double* out_sens, double* out_lam, int* reason, int* which, int nbody,
                 const int* bodies, double* out_xpos, double* out_xmat) {
  const int nq = m->nq, nv = m->nv, ns = m->nsensordata;
  double t_prev = 0.0;
  int done = 0;
  *reason = 0;
  *which = -1;
  for (int i = 0; i < n; i++) {
    const double ti = t_eval[i], gap = ti - t_prev;
    if (gap > 0.0) {
      double c = ceil(gap / dt_max * (1.0 - 1e-12));
      long nstep = c < 1.0 ? 1 : (long)c;
      m->opt.timestep = gap / (double)nstep;
      for (long s = 0; s < nstep; s++) mj_step(m, d);
      d->time = ti;
    }
    t_prev = ti;
    mj_forward(m, d);
    // MuJoCo resets the state on a non-finite or huge position, velocity or acceleration
    // (mj_checkPos, mj_checkVel, mj_checkAcc): any of them ends the run.
    if (d->warning[mjWARN_BADQACC].number + d->warning[mjWARN_BADQVEL].number +
            d->warning[mjWARN_BADQPOS].number > badqacc) { *reason = 1; break; }
    int finite = 1;
    for (int j = 0; j < nq && finite; j++) finite = isfinite(d->qpos[j]);
    for (int j = 0; j < nv && finite; j++) finite = isfinite(d->qvel[j]);
    if (!finite) { *reason = 2; break; }
    for (int w = 0; w < nwall; w++) {
      const double x = d->qpos[wall_adr[w]], y = d->qpos[wall_adr[w] + 1];
      if (x * x + y * y > wall_r2[w]) { *reason = 3; *which = w; break; }
    }
    if (*reason) break;
    memcpy(out_qpos + (size_t)i * nq, d->qpos, nq * sizeof(double));
    memcpy(out_qvel + (size_t)i * nv, d->qvel, nv * sizeof(double));
    if (ns) memcpy(out_sens + (size_t)i * ns, d->sensordata, ns * sizeof(double));
    if (nlam) memcpy(out_lam + (size_t)i * nlam, d->userdata + lam_adr, nlam * sizeof(double));
    for (int b = 0; b < nbody; b++) {
      memcpy(out_xpos + ((size_t)i * nbody + b) * 3, d->xpos + 3 * bodies[b], 3 * sizeof(double));
      memcpy(out_xmat + ((size_t)i * nbody + b) * 9, d->xmat + 9 * bodies[b], 9 * sizeof(double));
    }
    done = i + 1;
  }
  m->opt.timestep = dt_max;
  return done;
}

// x, xdot, xddot (into xva) of drive `drive`'s motion at time t, as the plugin's instance
// `instance` of d computes them at a step (its state's motion, its tables); -1 if there is
// no such instance or drive.  For tests: the motions equal sloshsim's scalar_motion to the bit.
int sloshsim_motion_at(const mjModel* m, const mjData* d, int instance, int drive, double t, double* xva) {
  if (instance < 0 || instance >= m->nplugin) return -1;
  const Slosh* s = (const Slosh*)d->plugin_data[instance];
  if (!s || drive < 0 || drive >= s->cfg.ndrive) return -1;
  const MotionConfig mo = read_motion(d->plugin_state + m->plugin_stateadr[instance] + MOTION_FIELDS * drive);
  motion(&s->cfg, &mo, t, xva, xva + 1, xva + 2);
  return 0;
}

// The MuJoCo version the library was compiled against (sloshsim checks it before loading).
int sloshsim_passive_mujoco_version(void) { return mjVERSION_HEADER; }

mjPLUGIN_LIB_INIT(sloshsim_passive) {
  mjpPlugin plugin;
  mjp_defaultPlugin(&plugin);
  plugin.name = "sloshsim.passive";
  plugin.capabilityflags |= mjPLUGIN_PASSIVE;
  static const char* attributes[] = {"masses", "drives", "motions", "beta", "blocks", "output", "tables"};
  plugin.nattribute = sizeof(attributes) / sizeof(attributes[0]);
  plugin.attributes = attributes;
  plugin.nstate = slosh_nstate;
  plugin.init = slosh_init;
  plugin.destroy = slosh_destroy;
  plugin.copy = slosh_copy;
  plugin.reset = slosh_reset;
  plugin.compute = slosh_plugin_compute;
  mjp_registerPlugin(&plugin);
}
