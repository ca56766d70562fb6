/* The single-pass C baseline of the speed benchmark: depth image -> points -> regions -> boxes.
 *
 * What a careful C programmer would write for the job, in one pass per step and with every
 * buffer allocated once per frame size (as a stream would): back-projection with the pinhole
 * model (x = (col - cx) z / fx, y = (row - cy) z / fy, float32), 4-connected components
 * whose neighbours are joined when both have a point closer than MAX_GAP metres (two raster
 * passes, provisional labels and their equivalence table), components under MIN_SIZE pixels dropped, the others numbered 1..R in
 * raster order of their first pixel, then per region: its centroid and covariance (one pass
 * of sums), the three principal axes (Jacobi sweeps on the 3 x 3 covariance) and the box
 * extents along them (a second pass over the region's pixels).
 *
 * Usage: single_pass FX FY CX CY MAX_GAP MIN_SIZE REPEATS < list
 * Each line of the list: "IN OUT". IN holds int32 H, int32 W, then H*W float32 depth in
 * metres (NaN or <= 0: no reading). OUT receives H*W int32 labels, then per region
 * (int32 R first) float64 n, centroid[3], extents[3] (metres, longest first).
 * Prints one line per frame: "IN min_ms median_ms R", the process CPU time of one frame
 * (back-projection to boxes; reading and writing the files are outside the clock) over
 * REPEATS runs.
 */
#define _POSIX_C_SOURCE 199309L
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct {
    int h, w, cap_regions;
    float *depth, *xyz, *ray;
    int32_t *label, *parent, *size, *renumber;
    double *sums;    /* per region: n, sx, sy, sz, sxx, sxy, sxz, syy, syz, szz */
    double *axes;    /* per region: 3 x 3, rows are the principal axes */
    double *bounds;  /* per region: min[3], max[3] along the axes */
} Buffers;

static double cpu_ms(void) {
    struct timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return 1e3 * (double)t.tv_sec + 1e-6 * (double)t.tv_nsec;
}

static void *checked(void *p) {
    if (!p) {
        fprintf(stderr, "single_pass: out of memory\n");
        exit(2);
    }
    return p;
}

static void alloc_buffers(Buffers *b, int h, int w) {
    size_t n = (size_t)h * (size_t)w;
    b->h = h;
    b->w = w;
    b->depth = checked(malloc(n * sizeof(float)));
    b->xyz = checked(malloc(3 * n * sizeof(float)));
    b->ray = checked(malloc((size_t)w * sizeof(float)));
    b->label = checked(malloc(n * sizeof(int32_t)));
    b->parent = checked(malloc(n * sizeof(int32_t)));
    b->size = checked(malloc(n * sizeof(int32_t)));
    b->renumber = checked(malloc(n * sizeof(int32_t)));
    b->cap_regions = (int)n + 1; /* at most one region per pixel */
    b->sums = checked(malloc((size_t)b->cap_regions * 10 * sizeof(double)));
    b->axes = checked(malloc((size_t)b->cap_regions * 9 * sizeof(double)));
    b->bounds = checked(malloc((size_t)b->cap_regions * 6 * sizeof(double)));
}

static void free_buffers(Buffers *b) {
    free(b->depth);
    free(b->xyz);
    free(b->ray);
    free(b->label);
    free(b->parent);
    free(b->size);
    free(b->renumber);
    free(b->sums);
    free(b->axes);
    free(b->bounds);
}

static void backproject(Buffers *b, float fx, float fy, float cx, float cy) {
    for (int c = 0; c < b->w; ++c) b->ray[c] = ((float)c - cx) / fx; /* ray slopes, once */
    for (int r = 0; r < b->h; ++r) {
        float ry = ((float)r - cy) / fy;
        const float *z = b->depth + (size_t)r * b->w;
        float *p = b->xyz + 3 * (size_t)r * b->w;
        for (int c = 0; c < b->w; ++c, p += 3) {
            if (z[c] > 0.0f) { /* false for NaN */
                p[0] = z[c] * b->ray[c];
                p[1] = z[c] * ry;
                p[2] = z[c];
            } else {
                p[0] = p[1] = p[2] = NAN;
            }
        }
    }
}

static int32_t find(const int32_t *parent, int32_t a) {
    while (parent[a] != a) a = parent[a];
    return a;
}

/* Unite the sets of provisional labels a and b; the smaller root (the label issued first)
 * stays the root. Returns it. */
static int32_t unite(int32_t *parent, int32_t a, int32_t b) {
    a = find(parent, a);
    b = find(parent, b);
    if (a < b) {
        parent[b] = a;
        return a;
    }
    parent[a] = b;
    return b;
}

static int near(const float *p, const float *q, float gap2) {
    float dx = p[0] - q[0], dy = p[1] - q[1], dz = p[2] - q[2];
    return dx * dx + dy * dy + dz * dz < gap2; /* false when either has NaN */
}

/* The classic two-pass labelling: provisional labels in raster order with an equivalence
 * table (union-find over labels, not pixels), then one pass that resolves each pixel's label
 * and counts the sets, one that numbers the sets of at least min_size pixels 1..R in raster
 * order of their first pixel (a set's first pixel issued its smallest label) and sums their
 * points' moments. Returns R. */
static int components(Buffers *b, float gap, int min_size) {
    int h = b->h, w = b->w;
    float gap2 = gap * gap;
    int32_t n = h * w, issued = 0;
    int32_t *label = b->label, *parent = b->parent;
    for (int r = 0; r < h; ++r) {
        for (int c = 0; c < w; ++c) {
            int32_t i = r * w + c, lab = 0;
            const float *p = b->xyz + 3 * (size_t)i;
            if (p[2] == p[2]) {
                if (c > 0 && label[i - 1] && near(p, p - 3, gap2)) lab = label[i - 1];
                if (r > 0 && label[i - w] && label[i - w] != lab && near(p, p - 3 * (size_t)w, gap2))
                    lab = lab ? unite(parent, lab, label[i - w]) : label[i - w];
                if (!lab) {
                    lab = ++issued;
                    parent[lab] = lab;
                }
            }
            label[i] = lab;
        }
    }
    /* parents point to smaller labels: one ascending pass flattens the table */
    for (int32_t l = 1; l <= issued; ++l) {
        parent[l] = parent[parent[l]];
        b->size[l] = 0;
    }
    for (int32_t i = 0; i < n; ++i) {
        if (label[i]) b->size[parent[label[i]]]++;
    }
    int regions = 0;
    b->renumber[0] = 0;
    for (int32_t l = 1; l <= issued; ++l) {
        if (parent[l] == l) {
            b->renumber[l] = b->size[l] >= min_size ? ++regions : 0;
            if (b->renumber[l]) memset(b->sums + 10 * (size_t)regions, 0, 10 * sizeof(double));
        }
    }
    for (int32_t i = 0; i < n; ++i) {
        int32_t l = label[i] ? b->renumber[parent[label[i]]] : 0;
        label[i] = l;
        if (!l) continue;
        const float *p = b->xyz + 3 * (size_t)i;
        double x = p[0], y = p[1], z = p[2], *s = b->sums + 10 * (size_t)l;
        s[0] += 1.0;
        s[1] += x, s[2] += y, s[3] += z;
        s[4] += x * x, s[5] += x * y, s[6] += x * z, s[7] += y * y, s[8] += y * z, s[9] += z * z;
    }
    return regions;
}

/* Eigenvectors of a symmetric 3 x 3 matrix by cyclic Jacobi rotations: rows of v. */
static void jacobi3(double a[3][3], double v[3][3], double eig[3]) {
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) v[i][j] = i == j ? 1.0 : 0.0;
    for (int sweep = 0; sweep < 50; ++sweep) {
        double off = fabs(a[0][1]) + fabs(a[0][2]) + fabs(a[1][2]);
        if (off < 1e-30) break;
        for (int p = 0; p < 2; ++p) {
            for (int q = p + 1; q < 3; ++q) {
                if (fabs(a[p][q]) < 1e-300) continue;
                double theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                double t = (theta >= 0 ? 1.0 : -1.0) / (fabs(theta) + sqrt(theta * theta + 1.0));
                double c = 1.0 / sqrt(t * t + 1.0), s = t * c;
                for (int k = 0; k < 3; ++k) { /* a <- a J */
                    double akp = a[k][p], akq = a[k][q];
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; ++k) { /* a <- J^T a */
                    double apk = a[p][k], aqk = a[q][k];
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for (int k = 0; k < 3; ++k) { /* v <- J^T v (rows are vectors) */
                    double vpk = v[p][k], vqk = v[q][k];
                    v[p][k] = c * vpk - s * vqk;
                    v[q][k] = s * vpk + c * vqk;
                }
            }
        }
    }
    for (int i = 0; i < 3; ++i) eig[i] = a[i][i];
}

static void boxes(Buffers *b, int regions) {
    size_t n = (size_t)b->h * b->w;
    for (int l = 1; l <= regions; ++l) {
        double *s = b->sums + 10 * (size_t)l, m = s[0];
        double mx = s[1] / m, my = s[2] / m, mz = s[3] / m;
        double cov[3][3] = {{s[4] / m - mx * mx, s[5] / m - mx * my, s[6] / m - mx * mz},
                            {0, s[7] / m - my * my, s[8] / m - my * mz},
                            {0, 0, s[9] / m - mz * mz}};
        cov[1][0] = cov[0][1], cov[2][0] = cov[0][2], cov[2][1] = cov[1][2];
        double v[3][3], eig[3];
        jacobi3(cov, v, eig);
        /* longest axis first: order the rows by eigenvalue, descending */
        int o[3] = {0, 1, 2};
        for (int i = 0; i < 2; ++i)
            for (int j = i + 1; j < 3; ++j)
                if (eig[o[j]] > eig[o[i]]) {
                    int t = o[i];
                    o[i] = o[j];
                    o[j] = t;
                }
        double *ax = b->axes + 9 * (size_t)l, *bd = b->bounds + 6 * (size_t)l;
        for (int i = 0; i < 3; ++i) {
            for (int k = 0; k < 3; ++k) ax[3 * i + k] = v[o[i]][k];
            bd[i] = INFINITY;
            bd[3 + i] = -INFINITY;
        }
    }
    for (size_t i = 0; i < n; ++i) {
        int32_t l = b->label[i];
        if (!l) continue;
        const float *p = b->xyz + 3 * i;
        const double *ax = b->axes + 9 * (size_t)l;
        double *bd = b->bounds + 6 * (size_t)l;
        for (int k = 0; k < 3; ++k) {
            double t = ax[3 * k] * p[0] + ax[3 * k + 1] * p[1] + ax[3 * k + 2] * p[2];
            if (t < bd[k]) bd[k] = t;
            if (t > bd[3 + k]) bd[3 + k] = t;
        }
    }
}

static int one_frame(Buffers *b, const float k[4], float gap, int min_size) {
    backproject(b, k[0], k[1], k[2], k[3]);
    int regions = components(b, gap, min_size);
    boxes(b, regions);
    return regions;
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static int read_depth(const char *path, Buffers *b) {
    FILE *f = fopen(path, "rb");
    if (!f) return 0;
    int32_t hw[2];
    int ok = fread(hw, 4, 2, f) == 2 && hw[0] > 0 && hw[1] > 0;
    if (ok && (hw[0] != b->h || hw[1] != b->w)) {
        if (b->depth) free_buffers(b);
        alloc_buffers(b, hw[0], hw[1]);
    }
    size_t n = (size_t)b->h * b->w;
    ok = ok && fread(b->depth, sizeof(float), n, f) == n;
    fclose(f);
    return ok;
}

static int write_result(const char *path, const Buffers *b, int regions) {
    FILE *f = fopen(path, "wb");
    if (!f) return 0;
    size_t n = (size_t)b->h * b->w;
    int32_t r = regions;
    int ok = fwrite(b->label, sizeof(int32_t), n, f) == n && fwrite(&r, 4, 1, f) == 1;
    for (int l = 1; ok && l <= regions; ++l) {
        const double *s = b->sums + 10 * (size_t)l, *bd = b->bounds + 6 * (size_t)l;
        double row[7] = {s[0], s[1] / s[0], s[2] / s[0], s[3] / s[0],
                         bd[3] - bd[0], bd[4] - bd[1], bd[5] - bd[2]};
        ok = fwrite(row, sizeof(double), 7, f) == 7;
    }
    return fclose(f) == 0 && ok;
}

int main(int argc, char **argv) {
    if (argc != 8) {
        fprintf(stderr, "usage: single_pass FX FY CX CY MAX_GAP MIN_SIZE REPEATS < list\n");
        return 2;
    }
    float k[4] = {strtof(argv[1], NULL), strtof(argv[2], NULL), strtof(argv[3], NULL),
                  strtof(argv[4], NULL)};
    float gap = strtof(argv[5], NULL);
    int min_size = atoi(argv[6]), repeats = atoi(argv[7]);
    if (repeats < 1) repeats = 1;
    double *ms = checked(malloc((size_t)repeats * sizeof(double)));
    Buffers b = {0};
    char in[4096], out[4096];
    while (scanf("%4095s %4095s", in, out) == 2) {
        if (!read_depth(in, &b)) {
            fprintf(stderr, "single_pass: cannot read %s\n", in);
            return 1;
        }
        int regions = 0;
        for (int t = 0; t < repeats; ++t) {
            double t0 = cpu_ms();
            regions = one_frame(&b, k, gap, min_size);
            ms[t] = cpu_ms() - t0;
        }
        if (!write_result(out, &b, regions)) {
            fprintf(stderr, "single_pass: cannot write %s\n", out);
            return 1;
        }
        qsort(ms, (size_t)repeats, sizeof(double), by_value);
        double median = repeats % 2 ? ms[repeats / 2] : 0.5 * (ms[repeats / 2 - 1] + ms[repeats / 2]);
        printf("%s %.4f %.4f %d\n", in, ms[0], median, regions);
        fflush(stdout);
    }
    free(ms);
    if (b.depth) free_buffers(&b);
    return 0;
}
