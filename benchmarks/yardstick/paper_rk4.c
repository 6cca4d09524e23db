/*
 * The C yardstick of issue 13: the right-hand side and batched fixed-step RK4 loop of the
 * dimensionless 24-DOF herringbone model (the paper train), the same arithmetic as the package's
 * compiled numba train kernel (herringbone.systems.train_batch.TrainBatch), hand-tuned for speed.
 * It lives in benchmarks/ and is compiled at benchmark or test time by
 * benchmarks/yardstick/build.py; it is not part of the package.
 *
 * Plain C99. With -march=native on a CPU with AVX-512 (__AVX512F__), the ball contacts of a
 * block are evaluated with 512-bit intrinsics and delta^1.5 = delta * sqrt(delta) comes from the
 * 14-bit reciprocal square root refined by one third-order Newton (Householder) step; otherwise a
 * portable loop with sqrt() (vectorised by the compiler when math errno is off). OpenMP (when the
 * compiler has it) runs the blocks of points on the cores.
 *
 * Same model, layout and scheme as the numba kernel:
 *   - state y[s, p], s = 0..47 (24 dimensionless displacements, then their tau-derivatives), the
 *     point index p innermost; blocks of YARD_BW points (a compile-time width, 8 or 16 by default;
 *     the last block is padded with copies of its last point, whose results are discarded);
 *   - per-point parameters copied into block-local arrays (unit stride over the block);
 *   - time levels (mesh stiffness, transmission error terms, the cosine of the load fluctuation,
 *     ball direction cosines) evaluated once per half-step for the whole block, the phase angles
 *     by angle addition to a base evaluated directly every RESYNC steps (no drift, no
 *     trigonometric call per step; the terms at half-step j depend on j alone);
 *   - balls skipped for the whole block when a bound on their deflection over the block stays
 *     below the smallest clearance (as the numba kernel), and, in the AVX-512 path, for each
 *     vector of 8 points when none of them is in contact. Both skip only exact zeros.
 * Where it departs from the kernel, for speed: the right-hand side returns the forces and the RK4
 * loop keeps the weighted stage sum S = k1 + 2 k2 + 2 k3 (positions take the stage velocities,
 * velocities the forces times dtau/2 M^-1), so no stage derivative is stored; the external force
 * is formed inside the right-hand side; the topology can be compiled in (YARD_FIXED below), and
 * then, with AVX-512, the forces of 8 points are formed with all 24 rows in registers; the
 * compiler fuses multiply-adds. It does not promise the kernel's bit-identity across batch
 * compositions (FMA contraction and the reciprocal square root change the last bits); it agrees
 * with it to round-off (tests/kernels/test_c_yardstick.py derives the tolerances).
 *
 * ABI (ctypes, see build.py): yard_params holds the yardstick's packed arrays (the layout of
 * benchmarks/yardstick/layout.py, PARAM_ORDER; filled from a train's spec by pack.py, the DOFs in
 * the order layout.PAPER_DOFS) as pointers to C-contiguous float64 / int64 data.
 */

#include <math.h>
#include <float.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#ifdef _OPENMP
#include <omp.h>
#endif

#if defined(__AVX512F__) && !defined(YARD_NO_AVX512)
#include <immintrin.h>
#define YARD_AVX512 1
#else
#define YARD_AVX512 0
#endif

#ifndef YARD_BW
#if YARD_AVX512 && defined(YARD_FIXED)
#define YARD_BW 8   /* (the fastest width measured for each path on a Xeon with AVX-512) */
#else
#define YARD_BW 16
#endif
#endif
#define BW YARD_BW
#if YARD_AVX512 && (BW % 8 != 0)
#error "YARD_BW must be a multiple of 8 for the AVX-512 path"
#endif

#define NQ 24
#define NS 48
#define RESYNC 16
#define NK (2 * RESYNC + 1)
#define ALIGN 64
#define YARD_PI 3.14159265358979323846

#if defined(__GNUC__) || defined(__clang__)
#define ASSUME_ALIGNED(ptr) ((double *)__builtin_assume_aligned((ptr), ALIGN))
#else
#define ASSUME_ALIGNED(ptr) (ptr)
#endif

#ifdef _OPENMP
#define SIMD _Pragma("omp simd")
#define SIMD_MAX_RHO2 _Pragma("omp simd reduction(max : rho2)")
#else
#define SIMD
#define SIMD_MAX_RHO2
#endif

/*
 * The topology (which DOFs the elements, meshes and bearings connect, the numbers of harmonics and
 * balls, the contact exponents) is read from yard_params at run time, or, when build.py passes a
 * header defining YARD_FIXED (-include), from compile-time constants made from the same packed
 * arrays, so that the compiler unrolls the element, mesh and ball loops with constant indices.
 */
#ifdef YARD_FIXED
#define T_NEL(q) YF_NEL
#define T_ELI(q, e) YF_EL_I[e]
#define T_ELJ(q, e) YF_EL_J[e]
#define T_NMD(q) YF_NMD
#define T_MDOF(q, m, k) YF_MESH_DOF[(m) * YF_NMD + (k)]
#define T_NH(q) YF_NH
#define T_NBEAR(q) YF_NBEAR
#define T_BDOF(q, b, c) YF_BRG_DOF[2 * (b) + (c)]
#define T_NBALLS(q, b) YF_N_BALLS[b]
#define T_ZMAX(q) YF_ZMAX
#define T_BEXP(q, b) YF_BRG_EXP[b]
#define T_CONTACT_ONLY(q) YF_CONTACT_ONLY
#else
#define T_NEL(q) ((q)->n_el)
#define T_ELI(q, e) ((q)->el_i[e])
#define T_ELJ(q, e) ((q)->el_j[e])
#define T_NMD(q) ((q)->n_mesh_dof)
#define T_MDOF(q, m, k) ((q)->mesh_dof[(m) * (q)->n_mesh_dof + (k)])
#define T_NH(q) ((q)->n_harm)
#define T_NBEAR(q) ((q)->n_bear)
#define T_BDOF(q, b, c) ((q)->brg_dof[2 * (b) + (c)])
#define T_NBALLS(q, b) ((q)->n_balls[b])
#define T_ZMAX(q) ((q)->zmax)
#define T_BEXP(q, b) ((q)->brg_exp[b])
#define T_CONTACT_ONLY(q) ((q)->contact_only)
#endif
#if defined(YARD_FIXED) && defined(__GNUC__) && !defined(__clang__)
#define UNROLL _Pragma("GCC unroll 64")
#elif defined(YARD_FIXED) && defined(__clang__)
#define UNROLL _Pragma("clang loop unroll(full)")
#else
#define UNROLL
#endif

/* The packed arrays (layout.py); per-point ones have a trailing axis of n_points (C order). */
typedef struct {
    int64_t n_points, n_el, n_mesh_dof, n_harm, n_bear, zmax;
    const double *minv;                  /* (24, P) */
    const int64_t *el_i, *el_j;          /* (ne,) */
    const double *el_k, *el_c;           /* (ne, P) */
    const int64_t *mesh_dof;             /* (2, nk) */
    const double *mesh_g;                /* (2, nk, P) */
    const double *kap0;                  /* (2, P) */
    const double *kap_a, *kap_b;         /* (2, nh, P) */
    const double *mesh_c, *mesh_b;       /* (2, P) */
    int64_t contact_only;
    const double *te_amp;                /* (2, P) */
    const double *te_phase;              /* (2,) */
    const double *f_const, *f_fluct;     /* (24, P) */
    double fluct_ratio;
    const int64_t *brg_dof;              /* (nbear, 2) */
    const double *brg_kn, *brg_clear;    /* (nbear, P) */
    const double *brg_exp;               /* (nbear,) */
    const int64_t *n_balls;              /* (nbear,) */
    const double *cage_ratio, *cage_phase; /* (nbear,) */
    const double *ball_c0, *ball_s0;     /* (nbear, zmax) */
    const double *omega;                 /* (P,) */
} yard_params;

/* Block-local storage of one thread: parameters, state, stages and three time levels. */
typedef struct {
    int npts;                            /* real points of the block (<= BW) */
    double *minv, *el_k, *el_c, *mesh_g, *kap0, *kap_a, *kap_b, *mesh_c, *mesh_b;
    double *te_amp, *teo, *fcf, *fff, *kn, *clr, *cmin, *hdt, *hm;
    double *Y, *Ys, *S, *acc, *t1, *t2;  /* state, stage state, RK4 sum (48, BW); forces (24, BW) */
    double *kap, *tev, *cf, *bc, *bs;    /* levels: (3,2,BW), (3,2,2,BW), (3,), (3,nbear,zmax) x2 */
    void *mem;
} yard_block;

/* Phase tables shared by all blocks: cos/sin of k h, r k h and rho_b k h (h = dpsi/2). */
typedef struct {
    double psi0, dpsi;
    int nrow;                            /* 2 + nbear */
    double *tc, *ts;                     /* (nrow, NK) */
    double cte[2], ste[2];
} yard_phase;

int yard_info(int64_t *out)
{
    /* out[0] AVX-512 path compiled in, out[1] block width, out[2] OpenMP, out[3] max threads */
    out[0] = YARD_AVX512;
    out[1] = BW;
#ifdef _OPENMP
    out[2] = 1;
    out[3] = omp_get_max_threads();
#else
    out[2] = 0;
    out[3] = 1;
#endif
    return 0;
}

/* ------------------------------------------------------------------------------------------- */
/* storage                                                                                      */
/* ------------------------------------------------------------------------------------------- */

static double *take(double **cur, size_t n)
{
    double *p = *cur;
    size_t nal = (n + ALIGN / sizeof(double) - 1) / (ALIGN / sizeof(double)) * (ALIGN / sizeof(double));
    *cur += nal;
    return p;
}

static int block_alloc(const yard_params *q, yard_block *B)
{
    size_t ne = (size_t)q->n_el, nk = (size_t)q->n_mesh_dof, nh = (size_t)q->n_harm;
    size_t nbr = (size_t)q->n_bear, zm = (size_t)q->zmax;
    size_t sizes[] = {
        NQ * BW, ne * BW, ne * BW, 2 * nk * BW, 2 * BW, 2 * nh * BW, 2 * nh * BW, 2 * BW, 2 * BW,
        2 * BW, 2 * BW, NQ * BW, NQ * BW, nbr * BW, nbr * BW, nbr, BW, NQ * BW,
        NS * BW, NS * BW, NS * BW, NQ * BW, BW, BW,
        3 * 2 * BW, 3 * 4 * BW, 3, 3 * nbr * zm, 3 * nbr * zm,
    };
    size_t total = 0, k, per = ALIGN / sizeof(double);
    double *cur;
    for (k = 0; k < sizeof(sizes) / sizeof(sizes[0]); ++k)
        total += (sizes[k] + per - 1) / per * per;
    B->mem = malloc((total + per) * sizeof(double));
    if (!B->mem)
        return -1;
    cur = (double *)(((uintptr_t)B->mem + ALIGN - 1) & ~(uintptr_t)(ALIGN - 1));
    k = 0;
    B->minv = take(&cur, sizes[k++]); B->el_k = take(&cur, sizes[k++]); B->el_c = take(&cur, sizes[k++]);
    B->mesh_g = take(&cur, sizes[k++]); B->kap0 = take(&cur, sizes[k++]); B->kap_a = take(&cur, sizes[k++]);
    B->kap_b = take(&cur, sizes[k++]); B->mesh_c = take(&cur, sizes[k++]); B->mesh_b = take(&cur, sizes[k++]);
    B->te_amp = take(&cur, sizes[k++]); B->teo = take(&cur, sizes[k++]); B->fcf = take(&cur, sizes[k++]);
    B->fff = take(&cur, sizes[k++]); B->kn = take(&cur, sizes[k++]); B->clr = take(&cur, sizes[k++]);
    B->cmin = take(&cur, sizes[k++]); B->hdt = take(&cur, sizes[k++]); B->hm = take(&cur, sizes[k++]);
    B->Y = take(&cur, sizes[k++]); B->Ys = take(&cur, sizes[k++]); B->S = take(&cur, sizes[k++]);
    B->acc = take(&cur, sizes[k++]); B->t1 = take(&cur, sizes[k++]); B->t2 = take(&cur, sizes[k++]);
    B->kap = take(&cur, sizes[k++]); B->tev = take(&cur, sizes[k++]); B->cf = take(&cur, sizes[k++]);
    B->bc = take(&cur, sizes[k++]); B->bs = take(&cur, sizes[k++]);
    return 0;
}

/* rows x BW block copy of columns p0..p0+npts-1 of a (rows, P) array, padded with the last column */
static void copy_cols(double *dst, const double *src, int64_t rows, int64_t P, int64_t p0, int npts)
{
    int64_t r;
    int p;
    for (r = 0; r < rows; ++r) {
        const double *s = src + r * P + p0;
        double *d = dst + r * BW;
        for (p = 0; p < BW; ++p)
            d[p] = s[p < npts ? p : npts - 1];
    }
}

static void block_params(const yard_params *q, yard_block *B, int64_t p0, int npts, double dpsi)
{
    int64_t P = q->n_points, b;
    int m, p;
    B->npts = npts;
    copy_cols(B->minv, q->minv, NQ, P, p0, npts);
    copy_cols(B->el_k, q->el_k, q->n_el, P, p0, npts);
    copy_cols(B->el_c, q->el_c, q->n_el, P, p0, npts);
    copy_cols(B->mesh_g, q->mesh_g, 2 * q->n_mesh_dof, P, p0, npts);
    copy_cols(B->kap0, q->kap0, 2, P, p0, npts);
    copy_cols(B->kap_a, q->kap_a, 2 * q->n_harm, P, p0, npts);
    copy_cols(B->kap_b, q->kap_b, 2 * q->n_harm, P, p0, npts);
    copy_cols(B->mesh_c, q->mesh_c, 2, P, p0, npts);
    copy_cols(B->mesh_b, q->mesh_b, 2, P, p0, npts);
    copy_cols(B->te_amp, q->te_amp, 2, P, p0, npts);
    copy_cols(B->fcf, q->f_const, NQ, P, p0, npts);
    copy_cols(B->fff, q->f_fluct, NQ, P, p0, npts);
    copy_cols(B->kn, q->brg_kn, q->n_bear, P, p0, npts);
    copy_cols(B->clr, q->brg_clear, q->n_bear, P, p0, npts);
    copy_cols(B->hdt, q->omega, 1, P, p0, npts);
    for (m = 0; m < 2; ++m)
        for (p = 0; p < BW; ++p)
            B->teo[m * BW + p] = B->te_amp[m * BW + p] * B->hdt[p];  /* te_amp omega */
    for (p = 0; p < BW; ++p)
        B->hdt[p] = 0.5 * (dpsi / B->hdt[p]);                        /* dtau / 2 */
    for (m = 0; m < NQ; ++m)
        for (p = 0; p < BW; ++p)
            B->hm[m * BW + p] = B->hdt[p] * B->minv[m * BW + p];      /* dtau / 2 M^-1 */
    for (b = 0; b < q->n_bear; ++b) {
        double c = B->clr[b * BW];
        for (p = 1; p < npts; ++p)
            c = B->clr[b * BW + p] < c ? B->clr[b * BW + p] : c;
        B->cmin[b] = c;
    }
}

/* ------------------------------------------------------------------------------------------- */
/* a time level and the right-hand side of one block                                           */
/* ------------------------------------------------------------------------------------------- */

/* Time level lv from cos/sin psi (c1, s1), cos(r psi) (cf), the cage angles' cos/sin (cc, cs). */
static void fill_level(const yard_params *q, yard_block *B, int lv, double c1, double s1, double cf,
                       const double *cc, const double *cs, const double *cte, const double *ste)
{
    int64_t nh = T_NH(q), zm = T_ZMAX(q), b, i, l;
    int m, p;
    for (m = 0; m < 2; ++m) {
        double *restrict kap = ASSUME_ALIGNED(B->kap + (lv * 2 + m) * BW);
        const double *restrict k0 = ASSUME_ALIGNED(B->kap0 + m * BW);
        double c = c1, s = s1, sp, cp;
        SIMD for (p = 0; p < BW; ++p)
            kap[p] = k0[p];
        for (l = 0; l < nh; ++l) {
            const double *restrict ka = ASSUME_ALIGNED(B->kap_a + (m * nh + l) * BW);
            const double *restrict kb = ASSUME_ALIGNED(B->kap_b + (m * nh + l) * BW);
            double cn = c * c1 - s * s1, sn = s * c1 + c * s1;
            SIMD for (p = 0; p < BW; ++p)
                kap[p] += ka[p] * c + kb[p] * s;
            c = cn;
            s = sn;
        }
        sp = s1 * cte[m] + c1 * ste[m];
        cp = c1 * cte[m] - s1 * ste[m];
        {
            double *restrict t0 = ASSUME_ALIGNED(B->tev + ((lv * 2 + 0) * 2 + m) * BW);
            double *restrict t1 = ASSUME_ALIGNED(B->tev + ((lv * 2 + 1) * 2 + m) * BW);
            const double *restrict ea = ASSUME_ALIGNED(B->te_amp + m * BW);
            const double *restrict eo = ASSUME_ALIGNED(B->teo + m * BW);
            SIMD for (p = 0; p < BW; ++p) {
                t0[p] = -ea[p] * sp;
                t1[p] = -eo[p] * cp;
            }
        }
    }
    B->cf[lv] = cf;  /* the external force f_const + f_fluct cos(r psi) is formed by rhs() */
    for (b = 0; b < T_NBEAR(q); ++b) {
        double ca = cc[b], sa = cs[b];
        double *bc = B->bc + (lv * T_NBEAR(q) + b) * zm, *bs = B->bs + (lv * T_NBEAR(q) + b) * zm;
        const double *c0 = q->ball_c0 + b * zm, *s0 = q->ball_s0 + b * zm;
        for (i = 0; i < T_NBALLS(q, b); ++i) {
            bc[i] = ca * c0[i] - sa * s0[i];
            bs[i] = sa * c0[i] + ca * s0[i];
        }
    }
}

/* The ball forces of bearing b on the x and y rows of acc (balls in contact only). */
static inline void bearing(const yard_params *q, yard_block *B, const double *Y, double *acc, int lv, int64_t b)
{
    int64_t ix = T_BDOF(q, b, 0), iy = T_BDOF(q, b, 1), zm = T_ZMAX(q), i;
    const double *restrict x = ASSUME_ALIGNED(Y + ix * BW);
    const double *restrict y = ASSUME_ALIGNED(Y + iy * BW);
    const double *restrict clr = ASSUME_ALIGNED(B->clr + b * BW);
    const double *restrict kn = ASSUME_ALIGNED(B->kn + b * BW);
    double *restrict ax = ASSUME_ALIGNED(acc + ix * BW);
    double *restrict ay = ASSUME_ALIGNED(acc + iy * BW);
    const double *bc = B->bc + (lv * T_NBEAR(q) + b) * zm, *bs = B->bs + (lv * T_NBEAR(q) + b) * zm;
    double cx = x[0], cy = y[0], rho2 = 0.0, rho, cm = B->cmin[b], lim, ex = T_BEXP(q, b);
    int p;
    (void)q;  /* (unused when the topology is compiled in) */
    /* every point of the block lies within rho of (cx, cy): ball i can only touch if
       cx cos + cy sin + rho reaches the smallest clearance of the block */
    /* (the padding points of a partial block are copies of its last point) */
    SIMD_MAX_RHO2 for (p = 0; p < BW; ++p) {
        double dx = x[p] - cx, dz = y[p] - cy, r2 = dx * dx + dz * dz;
        rho2 = r2 > rho2 ? r2 : rho2;
    }
    rho = sqrt(rho2);
    lim = cm - rho - 1e-9 * (fabs(cx) + fabs(cy) + rho + fabs(cm));
    if (ex != 1.5) {
        UNROLL for (i = 0; i < T_NBALLS(q, b); ++i) {
            double cb = bc[i], sb = bs[i];
            if (cx * cb + cy * sb < lim)
                continue;
            for (p = 0; p < BW; ++p) {
                double d = x[p] * cb + y[p] * sb - clr[p], f;
                d = d > 0.0 ? d : 0.0;
                f = kn[p] * pow(d, ex);
                ax[p] -= f * cb;
                ay[p] -= f * sb;
            }
        }
        return;
    }
#if YARD_AVX512
    {
        enum { NV = BW / 8 };
        __m512d X[NV], Yv[NV], CL[NV], KN[NV], FX[NV], FY[NV];
        const __m512d zero = _mm512_setzero_pd(), one = _mm512_set1_pd(1.0);
        const __m512d c38 = _mm512_set1_pd(0.375), c12 = _mm512_set1_pd(0.5);
        const __m512d tiny = _mm512_set1_pd(DBL_MIN);
        int v;
        for (v = 0; v < NV; ++v) {
            X[v] = _mm512_load_pd(x + 8 * v);
            Yv[v] = _mm512_load_pd(y + 8 * v);
            CL[v] = _mm512_load_pd(clr + 8 * v);
            KN[v] = _mm512_load_pd(kn + 8 * v);
            FX[v] = zero;
            FY[v] = zero;
        }
        UNROLL for (i = 0; i < T_NBALLS(q, b); ++i) {
            double cb = bc[i], sb = bs[i];
            __m512d vc, vs;
            if (cx * cb + cy * sb < lim)
                continue;  /* out of contact for every point of the block */
            vc = _mm512_set1_pd(cb);
            vs = _mm512_set1_pd(sb);
            for (v = 0; v < NV; ++v) {
                __m512d d = _mm512_sub_pd(_mm512_fmadd_pd(X[v], vc, _mm512_mul_pd(Yv[v], vs)), CL[v]);
                __mmask8 in = _mm512_cmp_pd_mask(d, zero, _CMP_GT_OQ);
                __m512d xd, r, e, f;
                if (!in)
                    continue;  /* no point of these 8 in contact */
                d = _mm512_maskz_mov_pd(in, d);
                /* r ~ 1/sqrt(d): 14-bit estimate, one third-order Newton step (relative error ~2^-40) */
                xd = _mm512_max_pd(d, tiny);
                r = _mm512_rsqrt14_pd(xd);
                e = _mm512_fnmadd_pd(_mm512_mul_pd(xd, r), r, one);
                r = _mm512_fmadd_pd(_mm512_mul_pd(r, e), _mm512_fmadd_pd(e, c38, c12), r);
                /* kn d^1.5 = kn d (d r) */
                f = _mm512_mul_pd(KN[v], _mm512_mul_pd(d, _mm512_mul_pd(d, r)));
                FX[v] = _mm512_fnmadd_pd(f, vc, FX[v]);
                FY[v] = _mm512_fnmadd_pd(f, vs, FY[v]);
            }
        }
        for (v = 0; v < NV; ++v) {
            _mm512_store_pd(ax + 8 * v, _mm512_add_pd(_mm512_load_pd(ax + 8 * v), FX[v]));
            _mm512_store_pd(ay + 8 * v, _mm512_add_pd(_mm512_load_pd(ay + 8 * v), FY[v]));
        }
    }
#else
    UNROLL for (i = 0; i < T_NBALLS(q, b); ++i) {
        double cb = bc[i], sb = bs[i];
        if (cx * cb + cy * sb < lim)
            continue;
        SIMD for (p = 0; p < BW; ++p) {
            double d = x[p] * cb + y[p] * sb - clr[p], f;
            d = d > 0.0 ? d : 0.0;
            f = kn[p] * d * sqrt(d);
            ax[p] -= f * cb;
            ay[p] -= f * sb;
        }
    }
#endif
}

#if YARD_AVX512 && defined(YARD_FIXED)
#include "paper_rk4_registers.h"
#else
/* The forces of the block at time level lv (M q'' = acc): state Y (48, BW) -> B->acc (24, BW). */
static void rhs(const yard_params *q, yard_block *B, const double *restrict Y, int lv)
{
    double *restrict acc = ASSUME_ALIGNED(B->acc);
    double *restrict t1 = ASSUME_ALIGNED(B->t1);
    double *restrict t2 = ASSUME_ALIGNED(B->t2);
    int64_t nk = T_NMD(q), e, k, b;
    int m, p;
    {
        const double *restrict a = ASSUME_ALIGNED(B->fcf);
        const double *restrict f = ASSUME_ALIGNED(B->fff);
        double cf = B->cf[lv];
        SIMD for (k = 0; k < NQ * BW; ++k)
            acc[k] = a[k] + f[k] * cf;
    }
    /* linear springs and dampers, elementwise */
    UNROLL for (e = 0; e < T_NEL(q); ++e) {
        int64_t i = T_ELI(q, e), j = T_ELJ(q, e);
        const double *restrict ke = ASSUME_ALIGNED(B->el_k + e * BW);
        const double *restrict ce = ASSUME_ALIGNED(B->el_c + e * BW);
        const double *restrict yi = ASSUME_ALIGNED(Y + i * BW);
        const double *restrict vi = ASSUME_ALIGNED(Y + (NQ + i) * BW);
        double *ai = ASSUME_ALIGNED(acc + i * BW);
        if (j >= 0) {
            const double *restrict yj = ASSUME_ALIGNED(Y + j * BW);
            const double *restrict vj = ASSUME_ALIGNED(Y + (NQ + j) * BW);
            double *aj = ASSUME_ALIGNED(acc + j * BW);
            SIMD for (p = 0; p < BW; ++p) {
                double f = ke[p] * (yi[p] - yj[p]) + ce[p] * (vi[p] - vj[p]);
                ai[p] -= f;
                aj[p] += f;
            }
        } else {
            SIMD for (p = 0; p < BW; ++p)
                ai[p] -= ke[p] * yi[p] + ce[p] * vi[p];
        }
    }
    /* meshes: dead zone (delta - clip(delta, -b, b)), time-varying stiffness, damping */
    for (m = 0; m < 2; ++m) {
        const double *restrict kap = ASSUME_ALIGNED(B->kap + (lv * 2 + m) * BW);
        const double *restrict mc = ASSUME_ALIGNED(B->mesh_c + m * BW);
        const double *restrict mb = ASSUME_ALIGNED(B->mesh_b + m * BW);
        memcpy(t1, B->tev + ((lv * 2 + 0) * 2 + m) * BW, sizeof(double) * BW);
        memcpy(t2, B->tev + ((lv * 2 + 1) * 2 + m) * BW, sizeof(double) * BW);
        UNROLL for (k = 0; k < nk; ++k) {
            int64_t d = T_MDOF(q, m, k);
            const double *restrict g = ASSUME_ALIGNED(B->mesh_g + (m * nk + k) * BW);
            const double *restrict yd = ASSUME_ALIGNED(Y + d * BW);
            const double *restrict vd = ASSUME_ALIGNED(Y + (NQ + d) * BW);
            SIMD for (p = 0; p < BW; ++p) {
                t1[p] += g[p] * yd[p];
                t2[p] += g[p] * vd[p];
            }
        }
        if (T_CONTACT_ONLY(q)) {
            SIMD for (p = 0; p < BW; ++p) {
                double delta = t1[p], bm = mb[p], lo = -bm, cl, gd, damp;
                cl = delta > lo ? delta : lo;
                cl = cl < bm ? cl : bm;
                gd = delta - cl;
                damp = mc[p] * t2[p];
                damp = gd != 0.0 ? damp : 0.0;
                t1[p] = kap[p] * gd + damp;
            }
        } else {
            SIMD for (p = 0; p < BW; ++p) {
                double delta = t1[p], bm = mb[p], lo = -bm, cl;
                cl = delta > lo ? delta : lo;
                cl = cl < bm ? cl : bm;
                t1[p] = kap[p] * (delta - cl) + mc[p] * t2[p];
            }
        }
        UNROLL for (k = 0; k < nk; ++k) {
            int64_t d = T_MDOF(q, m, k);
            const double *restrict g = ASSUME_ALIGNED(B->mesh_g + (m * nk + k) * BW);
            double *restrict ad = ASSUME_ALIGNED(acc + d * BW);
            SIMD for (p = 0; p < BW; ++p)
                ad[p] -= g[p] * t1[p];
        }
    }
    /* bearings: Hertz contact with radial clearance */
    UNROLL for (b = 0; b < T_NBEAR(q); ++b)
        bearing(q, B, Y, acc, lv, b);
}

#endif

/* ------------------------------------------------------------------------------------------- */
/* phases and the RK4 loop of one block                                                         */
/* ------------------------------------------------------------------------------------------- */

static int64_t floordiv(int64_t a, int64_t b)
{
    int64_t qt = a / b;
    return (a % b != 0 && ((a < 0) != (b < 0))) ? qt - 1 : qt;
}

/* cos (base[0][.]) and sin (base[1][.]) of psi, r psi and the cage angles at step w RESYNC */
static void phase_base(const yard_params *q, const yard_phase *ph, int64_t w, double *base)
{
    double psi = ph->psi0 + (double)(w * RESYNC) * ph->dpsi, a;
    int64_t b, nr = ph->nrow;
    base[0] = cos(psi);
    base[nr] = sin(psi);
    a = q->fluct_ratio * psi;
    base[1] = cos(a);
    base[nr + 1] = sin(a);
    for (b = 0; b < q->n_bear; ++b) {
        a = q->cage_phase[b] + q->cage_ratio[b] * psi;
        base[2 + b] = cos(a);
        base[nr + 2 + b] = sin(a);
    }
}

/* Fill level lv at global half-step j (window w of the base, updated if needed; returned). */
static int64_t level(const yard_params *q, yard_block *B, const yard_phase *ph, int lv, int64_t j, int64_t w,
                     double *base, double *cc, double *cs)
{
    int64_t wj = floordiv(j - 1, 2 * RESYNC), k, b, nr = ph->nrow;
    double c1, s1, cf;
    if (wj != w) {
        w = wj;
        phase_base(q, ph, w, base);
    }
    k = j - 2 * RESYNC * w;
    c1 = base[0] * ph->tc[k] - base[nr] * ph->ts[k];
    s1 = base[nr] * ph->tc[k] + base[0] * ph->ts[k];
    cf = base[1] * ph->tc[NK + k] - base[nr + 1] * ph->ts[NK + k];
    for (b = 0; b < q->n_bear; ++b) {
        const double *tc = ph->tc + (2 + b) * NK, *ts = ph->ts + (2 + b) * NK;
        cc[b] = base[2 + b] * tc[k] - base[nr + 2 + b] * ts[k];
        cs[b] = base[nr + 2 + b] * tc[k] + base[2 + b] * ts[k];
    }
    fill_level(q, B, lv, c1, s1, cf, cc, cs, ph->cte, ph->ste);
    return w;
}

/*
 * RK4 stage `stage` (0..3) of a block, with the weighted sum S = k1 + 2 k2 + 2 k3 accumulated:
 * position rows take the stage velocities, velocity rows the stage forces times dtau/2 M^-1 (hm).
 * Stages 0..2 leave the next stage state in Ys (at dtau/2, dtau/2, dtau); stage 3 advances Y.
 */
#ifndef YARD_FUSED_STAGES
static void rk4_stage(const yard_params *q, yard_block *B, int stage, int lv)
{
    double *restrict Y = ASSUME_ALIGNED(B->Y);
    double *restrict Ys = ASSUME_ALIGNED(B->Ys);
    double *restrict S = ASSUME_ALIGNED(B->S);
    const double *restrict acc = ASSUME_ALIGNED(B->acc);
    const double *restrict hdt = ASSUME_ALIGNED(B->hdt);
    const double c = stage == 2 ? 2.0 : 1.0;
    int64_t s;
    int p;
    rhs(q, B, stage == 0 ? Y : Ys, lv);
    for (s = 0; s < NQ; ++s) {
        double *restrict y0 = ASSUME_ALIGNED(Y + s * BW), *restrict v0 = ASSUME_ALIGNED(Y + (NQ + s) * BW);
        const double *restrict a = ASSUME_ALIGNED(acc + s * BW), *restrict hm = ASSUME_ALIGNED(B->hm + s * BW);
        double *restrict ys = ASSUME_ALIGNED(Ys + s * BW), *restrict vs = ASSUME_ALIGNED(Ys + (NQ + s) * BW);
        double *restrict sy = ASSUME_ALIGNED(S + s * BW), *restrict sv = ASSUME_ALIGNED(S + (NQ + s) * BW);
        if (stage == 0) {
            SIMD for (p = 0; p < BW; ++p) {
                ys[p] = y0[p] + hdt[p] * v0[p];
                vs[p] = v0[p] + hm[p] * a[p];
                sy[p] = v0[p];
                sv[p] = a[p];
            }
        } else if (stage < 3) {
            SIMD for (p = 0; p < BW; ++p) {
                double v = vs[p], f = a[p];
                sy[p] += 2.0 * v;
                sv[p] += 2.0 * f;
                ys[p] = y0[p] + c * hdt[p] * v;
                vs[p] = v0[p] + c * hm[p] * f;
            }
        } else {
            SIMD for (p = 0; p < BW; ++p) {
                y0[p] += hdt[p] * (1.0 / 3.0) * (sy[p] + vs[p]);
                v0[p] += hm[p] * (1.0 / 3.0) * (sv[p] + a[p]);
            }
        }
    }
}
#endif

typedef struct {
    double *y;
    int64_t step0, n_steps, spp, record_every, n_records, rec0;
    double *out;
    int64_t *diverged_at;
    double limit;
} yard_run;

static void run_block(const yard_params *q, yard_block *B, const yard_phase *ph, const yard_run *R, int64_t p0,
                      double *base, double *cc, double *cs)
{
    int64_t P = q->n_points, n, s, r = R->rec0, w;
    int npts = B->npts, n_alive = 0, ls = 0, le = 2, p, h;
    double *restrict Y = ASSUME_ALIGNED(B->Y);
    for (p = 0; p < npts; ++p)
        n_alive += R->diverged_at[p0 + p] < 0;
    if (n_alive == 0)
        return;
    for (s = 0; s < NS; ++s)
        for (p = 0; p < BW; ++p)
            Y[s * BW + p] = R->y[s * P + p0 + (p < npts ? p : npts - 1)];
    w = level(q, B, ph, ls, 2 * R->step0, INT64_MIN / 4, base, cc, cs);
    for (n = 0; n < R->n_steps; ++n) {
        int64_t gstep = R->step0 + n;
        int lm = 3 - ls - le;
        for (h = 0; h < 2; ++h)
            w = level(q, B, ph, h == 0 ? lm : le, 2 * gstep + 1 + h, w, base, cc, cs);
        rk4_stage(q, B, 0, ls);
        rk4_stage(q, B, 1, lm);
        rk4_stage(q, B, 2, lm);
        rk4_stage(q, B, 3, le);
        h = ls; ls = le; le = h;  /* the end level is the next step's start level */
        if ((gstep + 1) % R->record_every == 0) {
            if (r < R->n_records)
                for (s = 0; s < NS; ++s)
                    for (p = 0; p < npts; ++p)
                        R->out[(r * NS + s) * P + p0 + p] = Y[s * BW + p];
            r += 1;
        }
        if ((gstep + 1) % R->spp == 0 || n == R->n_steps - 1) {
            for (p = 0; p < npts; ++p) {
                if (R->diverged_at[p0 + p] < 0) {
                    for (s = 0; s < NS; ++s) {
                        if (!(fabs(Y[s * BW + p]) <= R->limit)) {
                            R->diverged_at[p0 + p] = gstep;
                            n_alive -= 1;
                            break;
                        }
                    }
                }
            }
            if (n_alive == 0)
                break;
        }
    }
    for (s = 0; s < NS; ++s)
        for (p = 0; p < npts; ++p)
            R->y[s * P + p0 + p] = Y[s * BW + p];
}

static int phase_init(const yard_params *q, yard_phase *ph, double psi0, int64_t spp)
{
    int64_t k, b;
    double h;
    ph->psi0 = psi0;
    ph->dpsi = 2.0 * YARD_PI / (double)spp;
    ph->nrow = (int)(2 + q->n_bear);
    ph->tc = (double *)malloc(sizeof(double) * 2 * ph->nrow * NK);
    if (!ph->tc)
        return -1;
    ph->ts = ph->tc + ph->nrow * NK;
    h = 0.5 * ph->dpsi;
    for (k = 0; k < NK; ++k) {
        double x = (double)k * h;
        ph->tc[k] = cos(x);
        ph->ts[k] = sin(x);
        ph->tc[NK + k] = cos(q->fluct_ratio * x);
        ph->ts[NK + k] = sin(q->fluct_ratio * x);
        for (b = 0; b < q->n_bear; ++b) {
            ph->tc[(2 + b) * NK + k] = cos(q->cage_ratio[b] * x);
            ph->ts[(2 + b) * NK + k] = sin(q->cage_ratio[b] * x);
        }
    }
    for (k = 0; k < 2; ++k) {
        ph->cte[k] = cos(q->te_phase[k]);
        ph->ste[k] = sin(q->te_phase[k]);
    }
    return 0;
}

/*
 * Advance every point n_steps RK4 steps in place: the semantics of TrainBatch.advance.
 * y (48, P); out (n_records, 48, P); diverged_at (P,). n_threads <= 0: OpenMP's default.
 * Returns 0, or -1 when memory ran out.
 */
int yard_rk4_run(const yard_params *q, double *y, int64_t step0, int64_t n_steps, int64_t spp, double psi0,
                 int64_t record_every, double *out, int64_t n_records, int64_t rec0, int64_t *diverged_at,
                 double limit, int n_threads)
{
    yard_phase ph;
    yard_run R;
    int64_t nblk = (q->n_points + BW - 1) / BW;
    int status = 0;
#ifndef _OPENMP
    (void)n_threads;
#endif
    if (q->n_points == 0 || n_steps <= 0)
        return 0;
    if (phase_init(q, &ph, psi0, spp))
        return -1;
    R.y = y; R.step0 = step0; R.n_steps = n_steps; R.spp = spp; R.record_every = record_every;
    R.n_records = n_records; R.rec0 = rec0; R.out = out; R.diverged_at = diverged_at; R.limit = limit;
#ifdef _OPENMP
    if (n_threads <= 0)
        n_threads = omp_get_max_threads();
    if (n_threads > nblk)
        n_threads = (int)nblk;
#pragma omp parallel num_threads(n_threads) reduction(min : status)
#endif
    {
        yard_block B;
        double *scratch = (double *)malloc(sizeof(double) * (4 * ph.nrow));
        if (block_alloc(q, &B) || !scratch) {
            status = -1;
        } else {
            int64_t ib;
#ifdef _OPENMP
#pragma omp for schedule(static)
#endif
            for (ib = 0; ib < nblk; ++ib) {
                int64_t p0 = ib * BW;
                int npts = (int)(q->n_points - p0 < BW ? q->n_points - p0 : BW);
                block_params(q, &B, p0, npts, ph.dpsi);
                run_block(q, &B, &ph, &R, p0, scratch, scratch + 2 * ph.nrow, scratch + 3 * ph.nrow);
            }
        }
        free(B.mem);
        free(scratch);
    }
    free(ph.tc);
    return status;
}

/* dy/dtau of all P points at excitation phase psi (every phase term evaluated directly). */
int yard_rhs(const yard_params *q, double psi, const double *y, double *dy)
{
    yard_block B;
    int64_t P = q->n_points, ib, nblk = (P + BW - 1) / BW, b, s;
    double cte[2], ste[2], *cc, *cs;
    int p;
    if (block_alloc(q, &B))
        return -1;
    cc = (double *)malloc(sizeof(double) * 2 * (q->n_bear + 1));
    if (!cc) {
        free(B.mem);
        return -1;
    }
    cs = cc + q->n_bear + 1;
    for (b = 0; b < q->n_bear; ++b) {
        double a = q->cage_phase[b] + q->cage_ratio[b] * psi;
        cc[b] = cos(a);
        cs[b] = sin(a);
    }
    for (b = 0; b < 2; ++b) {
        cte[b] = cos(q->te_phase[b]);
        ste[b] = sin(q->te_phase[b]);
    }
    for (ib = 0; ib < nblk; ++ib) {
        int64_t p0 = ib * BW;
        int npts = (int)(P - p0 < BW ? P - p0 : BW);
        block_params(q, &B, p0, npts, 1.0);
        fill_level(q, &B, 0, cos(psi), sin(psi), cos(q->fluct_ratio * psi), cc, cs, cte, ste);
        for (s = 0; s < NS; ++s)
            for (p = 0; p < BW; ++p)
                B.Y[s * BW + p] = y[s * P + p0 + (p < npts ? p : npts - 1)];
        rhs(q, &B, B.Y, 0);
        for (s = 0; s < NQ; ++s)
            for (p = 0; p < npts; ++p) {
                dy[s * P + p0 + p] = B.Y[(NQ + s) * BW + p];
                dy[(NQ + s) * P + p0 + p] = B.acc[s * BW + p] * B.minv[s * BW + p];
            }
    }
    free(B.mem);
    free(cc);
    return 0;
}
