/* Times CHOLMOD's supernodal Cholesky factorization (SuiteSparse; Chen, Davis, Hager &
 * Rajamanickam, ACM TOMS 35(3), 2008) of a symmetric Matrix Market matrix, as the
 * reference direct solver for ancf's LDLᵀ (`ancf factor-bench` on the same file).
 *
 * Build (Debian: apt-get install libsuitesparse-dev libopenblas-dev):
 *   gcc -O2 -o cholmod_factor scripts/cholmod_factor.c -I/usr/include/suitesparse -lcholmod
 * Run:
 *   OPENBLAS_NUM_THREADS=1 ./cholmod_factor K.mtx [repetitions] [ordering]
 * ordering: default (CHOLMOD's choice: AMD, and METIS/NESDIS too when AMD's fill is high;
 * the best is kept), amd, metis or nesdis. The dense kernels are BLAS's: their threads are
 * OpenBLAS's (OPENBLAS_NUM_THREADS). The analysis is timed once per repetition, the
 * numeric factorization (re-using the analysis, like ancf's Newton iterations) and one
 * solve each `repetitions` times; the minima are printed as one JSON object. */

#include <cholmod.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

static const char *ordering_name(int o) {
    switch (o) {
    case CHOLMOD_NATURAL: return "natural";
    case CHOLMOD_GIVEN: return "given";
    case CHOLMOD_AMD: return "amd";
    case CHOLMOD_METIS: return "metis";
    case CHOLMOD_NESDIS: return "nesdis";
    case CHOLMOD_COLAMD: return "colamd";
    default: return "other";
    }
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s K.mtx [repetitions] [default|amd|metis|nesdis]\n", argv[0]);
        return 2;
    }
    int reps = argc > 2 ? atoi(argv[2]) : 5;
    if (reps < 1) reps = 1;
    const char *ord = argc > 3 ? argv[3] : "default";
    FILE *f = fopen(argv[1], "r");
    if (!f) {
        fprintf(stderr, "cannot open %s\n", argv[1]);
        return 1;
    }
    cholmod_common c;
    cholmod_start(&c);
    c.supernodal = CHOLMOD_SUPERNODAL;
    if (strcmp(ord, "default") != 0) {
        c.nmethods = 1;
        c.postorder = 1;
        if (strcmp(ord, "amd") == 0) c.method[0].ordering = CHOLMOD_AMD;
        else if (strcmp(ord, "metis") == 0) c.method[0].ordering = CHOLMOD_METIS;
        else if (strcmp(ord, "nesdis") == 0) c.method[0].ordering = CHOLMOD_NESDIS;
        else {
            fprintf(stderr, "unknown ordering %s\n", ord);
            return 2;
        }
    }
    cholmod_sparse *A = cholmod_read_sparse(f, &c);
    fclose(f);
    if (!A || A->stype == 0) {
        fprintf(stderr, "%s: not a symmetric sparse matrix\n", argv[1]);
        return 1;
    }
    double t_analyze = 1e300, t_factor = 1e300, t_solve = 1e300;
    cholmod_factor *L = NULL;
    for (int r = 0; r < (reps < 3 ? reps : 3); r++) {
        if (L) cholmod_free_factor(&L, &c);
        double t = now();
        L = cholmod_analyze(A, &c);
        t = now() - t;
        if (!L) {
            fprintf(stderr, "cholmod_analyze failed (status %d)\n", c.status);
            return 1;
        }
        if (t < t_analyze) t_analyze = t;
    }
    cholmod_dense *b = cholmod_ones(A->nrow, 1, CHOLMOD_REAL, &c);
    cholmod_dense *x = NULL;
    for (int r = 0; r < reps; r++) {
        double t = now();
        int ok = cholmod_factorize(A, L, &c);
        t = now() - t;
        if (!ok || c.status != CHOLMOD_OK) {
            fprintf(stderr, "cholmod_factorize failed (status %d; not positive definite?)\n", c.status);
            return 1;
        }
        if (t < t_factor) t_factor = t;
        if (x) cholmod_free_dense(&x, &c);
        t = now();
        x = cholmod_solve(CHOLMOD_A, L, b, &c);
        t = now() - t;
        if (t < t_solve) t_solve = t;
    }
    printf("{\"solver\": \"cholmod %d.%d.%d supernodal\", \"n\": %zu, \"ordering\": \"%s\", "
           "\"factor_nonzeros\": %.0f, \"flops\": %.6e, \"supernodes\": %zu, "
           "\"analysis_seconds\": %.6f, \"numeric_seconds\": %.6f, \"solve_seconds\": %.6f, "
           "\"repetitions\": %d}\n",
           CHOLMOD_MAIN_VERSION, CHOLMOD_SUB_VERSION, CHOLMOD_SUBSUB_VERSION, A->nrow,
           ordering_name(c.method[c.selected].ordering), c.lnz - (double)A->nrow, c.fl,
           (size_t)L->nsuper, t_analyze, t_factor, t_solve, reps);
    cholmod_free_dense(&x, &c);
    cholmod_free_dense(&b, &c);
    cholmod_free_factor(&L, &c);
    cholmod_free_sparse(&A, &c);
    cholmod_finish(&c);
    return 0;
}
