/* A naive C Q-learning loop: the baseline the harness (bench/harness.py) compares carrot against.
 *
 * Reads a model written by the harness (little-endian):
 *   int32 S, A, T
 *   int64 offsets[S*A+1]   outcomes of (s, a) are k in offsets[s*A+a] .. offsets[s*A+a+1]
 *   int32 next[T]
 *   f64   cum[T]           cumulative probability of outcome k within its pair
 *   f64   reward[T]
 *   uint8 term[T]          whether outcome k ends the episode
 *   f64   start_cum[S]     cumulative start distribution
 * Usage: qlearning MODEL EPISODES TIME_LIMIT ALPHA GAMMA SEED
 * Prints: steps seconds mean_return_of_the_last_100_episodes
 * The learner is the harness's: eps = max(0.01, 0.999^episode) once per episode, epsilon-greedy with
 * ties broken at random, Q(s,a) += alpha (r + gamma max Q(s') [not after a terminal] - Q(s,a)).
 * Random numbers: splitmix64, a double from its top 53 bits. Compiled with gcc -O2 by the harness. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static uint64_t rng_state;
static inline uint64_t next_u64(void) {
    uint64_t z = (rng_state += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
}
static inline double uniform(void) { return (double)(next_u64() >> 11) * 0x1.0p-53; }

static void *read_or_die(FILE *f, size_t size, size_t n) {
    void *p = malloc(size * (n ? n : 1));
    if (!p || fread(p, size, n, f) != n) {
        fprintf(stderr, "qlearning: short model file\n");
        exit(1);
    }
    return p;
}

int main(int argc, char **argv) {
    if (argc != 7) {
        fprintf(stderr, "usage: qlearning MODEL EPISODES TIME_LIMIT ALPHA GAMMA SEED\n");
        return 2;
    }
    FILE *f = fopen(argv[1], "rb");
    if (!f) {
        perror(argv[1]);
        return 1;
    }
    int32_t *hdr = read_or_die(f, sizeof(int32_t), 3);
    int S = hdr[0], A = hdr[1], T = hdr[2];
    int64_t *off = read_or_die(f, sizeof(int64_t), (size_t)S * A + 1);
    int32_t *nxt = read_or_die(f, sizeof(int32_t), T);
    double *cum = read_or_die(f, sizeof(double), T);
    double *rew = read_or_die(f, sizeof(double), T);
    uint8_t *term = read_or_die(f, 1, T);
    double *start_cum = read_or_die(f, sizeof(double), S);
    fclose(f);
    long episodes = atol(argv[2]);
    long time_limit = atol(argv[3]);
    double alpha = atof(argv[4]), gamma = atof(argv[5]);
    rng_state = strtoull(argv[6], NULL, 10);
    double *Q = calloc((size_t)S * A, sizeof(double));
    double *last_returns = calloc(100, sizeof(double));

    struct timespec t0, t1;
    clock_gettime(CLOCK_MONOTONIC, &t0);
    long steps = 0;
    for (long ep = 0; ep < episodes; ep++) {
        double eps = pow(0.999, (double)ep);
        if (eps < 0.01) eps = 0.01;
        double u = uniform();
        int s = 0;
        while (s < S - 1 && u >= start_cum[s]) s++;
        double ret = 0.0;
        for (long t = 0; t < time_limit; t++) {
            double *q = Q + (size_t)s * A;
            int a;
            if (uniform() < eps) {
                a = (int)(uniform() * A);
            } else {
                double m = q[0];
                int ties = 1;
                a = 0;
                for (int b = 1; b < A; b++) {
                    if (q[b] > m) { m = q[b]; a = b; ties = 1; }
                    else if (q[b] == m) ties++;
                }
                if (ties > 1) {
                    int k = (int)(uniform() * ties);
                    for (int b = 0; b < A; b++)
                        if (q[b] == m && k-- == 0) { a = b; break; }
                }
            }
            int64_t k = off[(size_t)s * A + a], end = off[(size_t)s * A + a + 1] - 1;
            double v = uniform();
            while (k < end && v >= cum[k]) k++;
            int s2 = nxt[k];
            double r = rew[k];
            double target = r;
            if (!term[k]) {
                double *q2 = Q + (size_t)s2 * A, m2 = q2[0];
                for (int b = 1; b < A; b++) if (q2[b] > m2) m2 = q2[b];
                target += gamma * m2;
            }
            q[a] += alpha * (target - q[a]);
            ret += r;
            steps++;
            if (term[k]) break;
            s = s2;
        }
        last_returns[ep % 100] = ret;
    }
    clock_gettime(CLOCK_MONOTONIC, &t1);
    double secs = (t1.tv_sec - t0.tv_sec) + 1e-9 * (t1.tv_nsec - t0.tv_nsec);
    long n = episodes < 100 ? episodes : 100;
    double sum = 0.0;
    for (long i = 0; i < n; i++) sum += last_returns[i];
    printf("%ld %.9f %.6f\n", steps, secs, n ? sum / n : 0.0);
    return 0;
}
