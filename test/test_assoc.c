/* Data association: the spatial index finds exactly what a brute-force scan finds, maximum
 * likelihood, the gate, the ignore band, one landmark per observation per scan, known ids. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <math.h>

#include <cmocka.h>

#include "assoc_core.h"
#include "helpers.h"
#include "internal.h"

static lslam_filter_t *g_f;

static int setup(void **state)
{
    (void)state;
    g_f = new_filter();
    return g_f == NULL;
}

static int teardown(void **state)
{
    (void)state;
    free(g_f);
    return 0;
}

/* Euclidean distance / 0.5 m as Mahalanobis distance: d2 = |m - w|^2 / 0.25 */
static int eval_euclid(const lslam_filter_t *f, const lslam_particle_t *pt, uint16_t k, uint16_t l, float *d2,
                       float *ll)
{
    float q[2];
    lslam_lm_pos(f, pt, l, q);
    const float dx = q[0] - f->scratch.wpt[k][0];
    const float dy = q[1] - f->scratch.wpt[k][1];
    *d2 = (dx * dx + dy * dy) / 0.25f;
    *ll = -0.5f * *d2;
    return 0;
}

static lslam_particle_t *fresh(float gate, float newc)
{
    lslam_params_t p;
    bicycle_params(&p, LSLAM_FILTER_FASTSLAM1, 1);
    p.gate_chi2 = gate;
    p.new_chi2 = newc;
    p.search_radius_m = 3.0f;
    const lslam_pose_t s = {0, 0, 0};
    assert_int_equal(lslam_init(g_f, &p, &s, 1), LSLAM_OK);
    g_f->scan = 1;
    return &g_f->particle[0];
}

static void index_matches_brute_force(void **state)
{
    (void)state;
    lslam_particle_t *pt = fresh(9.0f, 9.0f);
    lslam_rng_t r;
    lslam_rng_seed(&r, 9);
    /* 300 landmarks scattered over 200 m x 200 m (negative coordinates and cell edges included) */
    for (int i = 0; i < 300; i++) {
        const float x = 200.0f * lslam_rng_uniform(&r) - 100.0f;
        const float y = 200.0f * lslam_rng_uniform(&r) - 100.0f;
        assert_int_not_equal(lslam_lm_add(g_f, pt, x, y, LSLAM_ID_UNKNOWN), LSLAM_NONE);
    }
    /* move a third of them (re-filing in the grid) */
    for (uint16_t l = 0; l < 300; l += 3) {
        pt->lm[l].m[0] += 7.3f;
        pt->lm[l].m[1] -= 4.1f;
        lslam_grid_move(g_f, pt, l, pt->lm[l].m[0], pt->lm[l].m[1]);
    }
    lslam_obs_t obs[LSLAM_MAX_OBS];
    int checked = 0;
    for (int trial = 0; trial < 200; trial++) {
        g_f->scan++;
        const uint16_t n = 8;
        for (uint16_t k = 0; k < n; k++) {
            /* query points near a random landmark or anywhere */
            const uint16_t l = (uint16_t)(lslam_rng_u32(&r) % 300u);
            g_f->scratch.wpt[k][0] = pt->lm[l].m[0] + 2.0f * lslam_rng_normal(&r);
            g_f->scratch.wpt[k][1] = pt->lm[l].m[1] + 2.0f * lslam_rng_normal(&r);
            obs[k] = (lslam_obs_t){10.0f, 0.0f, LSLAM_ID_UNKNOWN};
        }
        lslam_associate(g_f, pt, obs, n, (const float (*)[2])g_f->scratch.wpt, eval_euclid, NULL);
        for (uint16_t k = 0; k < n; k++) {
            /* brute force: nearest landmark within the 3 m search radius */
            float best = INFINITY;
            for (uint16_t l = 0; l < 300; l++) {
                const float dx = pt->lm[l].m[0] - g_f->scratch.wpt[k][0];
                const float dy = pt->lm[l].m[1] - g_f->scratch.wpt[k][1];
                const float d2 = dx * dx + dy * dy;
                if (d2 <= 9.0f && d2 / 0.25f < best) best = d2 / 0.25f;
            }
            assert_float_equal(g_f->scratch.as.min_d2[k], best, 1e-3 * (isinf(best) ? 0 : best + 1));
            if (isinf(best)) assert_true(isinf(g_f->scratch.as.min_d2[k]));
            checked++;
        }
    }
    assert_int_equal(checked, 1600);
}

static void likelier_landmark_wins_and_claims_are_exclusive(void **state)
{
    (void)state;
    lslam_particle_t *pt = fresh(9.0f, 30.0f);
    const uint16_t a = lslam_lm_add(g_f, pt, 10.0f, 0.0f, LSLAM_ID_UNKNOWN);
    const uint16_t b = lslam_lm_add(g_f, pt, 10.9f, 0.0f, LSLAM_ID_UNKNOWN);
    g_f->scan++;
    const lslam_obs_t obs[3] = {{1, 0, LSLAM_ID_UNKNOWN}, {1, 0, LSLAM_ID_UNKNOWN}, {1, 0, LSLAM_ID_UNKNOWN}};
    float w[3][2] = {{10.1f, 0.0f}, {10.2f, 0.0f}, {10.6f, 0.0f}};
    memcpy(g_f->scratch.wpt, w, sizeof(w));
    const uint16_t nm = lslam_associate(g_f, pt, obs, 3, (const float (*)[2])g_f->scratch.wpt, eval_euclid, NULL);
    /* obs 0 is nearest to a (d2 0.04), obs 2 is nearest to b (0.36 vs 1.44): two matches; obs 1
     * would take a too but a is claimed: it falls in the ignore band, not a new landmark */
    assert_int_equal(nm, 2);
    assert_int_equal(g_f->scratch.as.match[0], a);
    assert_int_equal(g_f->scratch.as.match[2], b);
    assert_int_equal(g_f->scratch.as.decision[1], DEC_IGNORE);
    assert_int_equal(g_f->scratch.as.mlist[0], 0); /* by decreasing likelihood */
    assert_true(g_f->cnt.conflicts >= 1);
    assert_int_equal(g_f->cnt.ignored, 1);
}

static void gate_ignore_band_and_new(void **state)
{
    (void)state;
    lslam_particle_t *pt = fresh(4.0f, 16.0f); /* gate at 1 m, new beyond 2 m (0.5 m units) */
    lslam_lm_add(g_f, pt, 0.0f, 0.0f, LSLAM_ID_UNKNOWN);
    g_f->scan++;
    const lslam_obs_t obs[3] = {{1, 0, LSLAM_ID_UNKNOWN}, {1, 0, LSLAM_ID_UNKNOWN}, {1, 0, LSLAM_ID_UNKNOWN}};
    float w[3][2] = {{0.9f, 0.0f}, {1.5f, 0.0f}, {2.5f, 0.0f}};
    memcpy(g_f->scratch.wpt, w, sizeof(w));
    lslam_associate(g_f, pt, obs, 3, (const float (*)[2])g_f->scratch.wpt, eval_euclid, NULL);
    assert_int_equal(g_f->scratch.as.decision[0], DEC_MATCH);
    assert_int_equal(g_f->scratch.as.decision[1], DEC_IGNORE);
    assert_int_equal(g_f->scratch.as.decision[2], DEC_NEW);
    /* alone in its scan, the observation in the band is still not a candidate (d2 9 > gate 4) */
    g_f->scan++;
    g_f->scratch.wpt[0][0] = 1.5f;
    g_f->scratch.wpt[0][1] = 0.0f;
    assert_int_equal(lslam_associate(g_f, pt, obs, 1, (const float (*)[2])g_f->scratch.wpt, eval_euclid, NULL), 0);
    assert_int_equal(g_f->scratch.as.decision[0], DEC_IGNORE);
}

/* The band's new landmarks (band_new_scans K, band_new_sep_m): an observation in the ignore band
 * of its nearest landmark starts a landmark when that landmark was seen within the last K scans
 * (K scans ago included, K + 1 not) and lies at least the separation from it (exactly it
 * included); counted in band_started, not in ignored. Never for an observation that lost a
 * candidate inside the gate to a likelier one, never on the farther of two band landmarks when
 * the nearer is stale, never under known association or while localising; off with K = 0 */
static uint16_t band_case(uint8_t K, float sep, uint32_t ago, float x, uint32_t *started, uint32_t *ignored)
{
    lslam_particle_t *pt = fresh(4.0f, 16.0f); /* gate at 1 m, new beyond 2 m (0.5 m units) */
    g_f->prm.band_new_scans = K;
    g_f->prm.band_new_sep_m = sep;
    const uint16_t a = lslam_lm_add(g_f, pt, 0.0f, 0.0f, LSLAM_ID_UNKNOWN); /* seen at scan 1 */
    g_f->scan += ago;
    const lslam_obs_t obs[1] = {{1, 0, LSLAM_ID_UNKNOWN}};
    g_f->scratch.wpt[0][0] = x;
    g_f->scratch.wpt[0][1] = 0.0f;
    assert_int_equal(lslam_associate(g_f, pt, obs, 1, (const float (*)[2])g_f->scratch.wpt, eval_euclid, NULL), 0);
    assert_int_equal(g_f->scratch.as.min_lm[0], a);
    *started = g_f->cnt.band_started;
    *ignored = g_f->cnt.ignored;
    return g_f->scratch.as.decision[0];
}

static void band_observations_beside_a_fresh_landmark_start_one(void **state)
{
    (void)state;
    uint32_t st, ig;
    /* 1.5 m from a landmark seen 3 scans ago (d2 9: in the band) */
    assert_int_equal(band_case(0, 0.5f, 3, 1.5f, &st, &ig), DEC_IGNORE); /* off */
    assert_true(st == 0 && ig == 1);
    assert_int_equal(band_case(3, 0.5f, 3, 1.5f, &st, &ig), DEC_NEW); /* fresh: K scans ago */
    assert_true(st == 1 && ig == 0);
    assert_int_equal(band_case(3, 0.5f, 4, 1.5f, &st, &ig), DEC_IGNORE); /* stale: K + 1 */
    assert_true(st == 0 && ig == 1);
    assert_int_equal(band_case(255, 0.5f, 255, 1.5f, &st, &ig), DEC_NEW);
    assert_int_equal(band_case(3, 1.5f, 1, 1.5f, &st, &ig), DEC_NEW); /* exactly the separation */
    assert_int_equal(band_case(3, 1.6f, 1, 1.5f, &st, &ig), DEC_IGNORE); /* nearer than it */
    assert_true(st == 0 && ig == 1);
    assert_int_equal(band_case(3, 0.0f, 0, 1.5f, &st, &ig), DEC_NEW); /* separation 0: any */
    assert_int_equal(band_case(3, 0.0f, 0, 2.5f, &st, &ig), DEC_NEW); /* beyond new_chi2: new anyway */
    assert_int_equal(st, 0);

    /* localising: ignored as ever (nothing is started) */
    lslam_particle_t *pt = fresh(4.0f, 16.0f);
    g_f->prm.band_new_scans = 3;
    g_f->prm.band_new_sep_m = 0.0f;
    g_f->prm.localise = 1;
    lslam_lm_add(g_f, pt, 0.0f, 0.0f, LSLAM_ID_UNKNOWN);
    g_f->scan++;
    const lslam_obs_t obs[3] = {{1, 0, LSLAM_ID_UNKNOWN}, {1, 0, LSLAM_ID_UNKNOWN}, {1, 0, LSLAM_ID_UNKNOWN}};
    g_f->scratch.wpt[0][0] = 1.5f;
    g_f->scratch.wpt[0][1] = 0.0f;
    lslam_associate(g_f, pt, obs, 1, (const float (*)[2])g_f->scratch.wpt, eval_euclid, NULL);
    assert_int_equal(g_f->scratch.as.decision[0], DEC_IGNORE);
    assert_int_equal(g_f->cnt.band_started, 0);

    /* the second of two observations inside the gate of one fresh landmark lost it to the first:
     * ignored, not started - the resolution's conflict, not the band */
    pt = fresh(4.0f, 16.0f);
    g_f->prm.band_new_scans = 3;
    g_f->prm.band_new_sep_m = 0.0f;
    lslam_lm_add(g_f, pt, 0.0f, 0.0f, LSLAM_ID_UNKNOWN);
    g_f->scan++;
    float w2[2][2] = {{0.1f, 0.0f}, {0.6f, 0.0f}};
    memcpy(g_f->scratch.wpt, w2, sizeof(w2));
    assert_int_equal(lslam_associate(g_f, pt, obs, 2, (const float (*)[2])g_f->scratch.wpt, eval_euclid, NULL), 1);
    assert_int_equal(g_f->scratch.as.decision[1], DEC_IGNORE);
    assert_true(g_f->cnt.band_started == 0 && g_f->cnt.ignored == 1);

    /* two landmarks with the observation in both bands: the nearer decides. A at 3.2 m stale
     * (seen at scan 1), B at 0 fresh; the observation 1.5 m from A, 1.7 m from B: ignored; with A
     * the fresh one and B stale, started - whichever of the two the search meets first and last
     * (B's cell first, then the geometry mirrored; each order of filing) */
    for (int run = 0; run < 8; run++) {
        const int fresh_a = run & 1, b_first = (run >> 1) & 1, mirror = run >> 2;
        /* mirrored: A at 0, B at 3.4 m, the observation 1.5 m from A and 1.9 m from B */
        const float xa = mirror ? 0.0f : 3.2f, xb = mirror ? 3.4f : 0.0f, xo = mirror ? 1.5f : 1.7f;
        pt = fresh(4.0f, 16.0f);
        g_f->prm.band_new_scans = 3;
        g_f->prm.band_new_sep_m = 0.5f;
        const uint16_t b0 = b_first ? lslam_lm_add(g_f, pt, xb, 0.0f, LSLAM_ID_UNKNOWN) : LSLAM_NONE;
        const uint16_t a = lslam_lm_add(g_f, pt, xa, 0.0f, LSLAM_ID_UNKNOWN);
        const uint16_t b = b_first ? b0 : lslam_lm_add(g_f, pt, xb, 0.0f, LSLAM_ID_UNKNOWN);
        g_f->scan += 10;
        pt->lm[a].last_seen = fresh_a ? g_f->scan : 1u;
        pt->lm[b].last_seen = fresh_a ? 1u : g_f->scan;
        g_f->scan++;
        g_f->scratch.wpt[0][0] = xo;
        g_f->scratch.wpt[0][1] = 0.0f;
        lslam_associate(g_f, pt, obs, 1, (const float (*)[2])g_f->scratch.wpt, eval_euclid, NULL);
        assert_int_equal(g_f->scratch.as.min_lm[0], a);
        assert_int_equal(g_f->scratch.as.decision[0], fresh_a ? DEC_NEW : DEC_IGNORE);
    }

    /* known association: an id seen twice in a scan is ignored the second time, never started */
    pt = fresh(4.0f, 16.0f);
    g_f->prm.known_association = 1;
    g_f->prm.band_new_scans = 3;
    g_f->prm.band_new_sep_m = 0.0f;
    lslam_lm_add(g_f, pt, 0.0f, 0.0f, 7u);
    g_f->scan++;
    const lslam_obs_t twice[2] = {{1, 0, 7u}, {1, 0, 7u}};
    float w3[2][2] = {{0.1f, 0.0f}, {1.5f, 0.0f}};
    memcpy(g_f->scratch.wpt, w3, sizeof(w3));
    lslam_associate(g_f, pt, twice, 2, (const float (*)[2])g_f->scratch.wpt, eval_euclid, NULL);
    assert_int_equal(g_f->scratch.as.decision[1], DEC_IGNORE);
    assert_int_equal(g_f->cnt.band_started, 0);
}

/* more landmarks near an observation than LSLAM_MAX_CANDIDATES: the kept candidates are the
 * nearest ones, in increasing distance */
static void candidates_are_the_nearest_in_order(void **state)
{
    (void)state;
    lslam_particle_t *pt = fresh(1000.0f, 2000.0f);
    lslam_rng_t r;
    lslam_rng_seed(&r, 12);
    const int n_lm = 3 * LSLAM_MAX_CANDIDATES;
    float d2s[3 * LSLAM_MAX_CANDIDATES];
    for (int i = 0; i < n_lm; i++) {
        const float x = 4.0f * lslam_rng_uniform(&r) - 2.0f, y = 4.0f * lslam_rng_uniform(&r) - 2.0f;
        lslam_lm_add(g_f, pt, x, y, LSLAM_ID_UNKNOWN);
        d2s[i] = (x * x + y * y) / 0.25f;
    }
    /* brute force: the LSLAM_MAX_CANDIDATES smallest distances (sorting the copy) */
    for (int i = 1; i < n_lm; i++)
        for (int j = i; j > 0 && d2s[j - 1] > d2s[j]; j--) {
            const float t = d2s[j];
            d2s[j] = d2s[j - 1];
            d2s[j - 1] = t;
        }
    g_f->scan++;
    const lslam_obs_t obs[1] = {{1, 0, LSLAM_ID_UNKNOWN}};
    g_f->scratch.wpt[0][0] = 0.0f;
    g_f->scratch.wpt[0][1] = 0.0f;
    lslam_associate(g_f, pt, obs, 1, (const float (*)[2])g_f->scratch.wpt, eval_euclid, NULL);
    assert_int_equal(g_f->scratch.as.n_pair, LSLAM_MAX_CANDIDATES);
    for (int i = 0; i < LSLAM_MAX_CANDIDATES; i++) {
        const uint16_t l = g_f->scratch.as.pair[i].lm;
        const float dx = pt->lm[l].m[0], dy = pt->lm[l].m[1];
        assert_float_equal(g_f->scratch.as.pair[i].d2, d2s[i], 1e-4 * (d2s[i] + 1));
        assert_float_equal((dx * dx + dy * dy) / 0.25f, d2s[i], 1e-4 * (d2s[i] + 1));
    }
    assert_int_equal(g_f->scratch.as.match[0], g_f->scratch.as.pair[0].lm); /* the likeliest */
}

static void out_of_range_observations_are_skipped(void **state)
{
    (void)state;
    lslam_particle_t *pt = fresh(9.0f, 9.0f);
    g_f->scan++;
    const lslam_obs_t obs[2] = {{31.0f, 0, LSLAM_ID_UNKNOWN}, {29.0f, 0, LSLAM_ID_UNKNOWN}};
    lslam_lm_add(g_f, pt, 31.0f, 0.0f, LSLAM_ID_UNKNOWN); /* where the far one points: not matched */
    g_f->scan++;
    g_f->scratch.wpt[0][0] = 31.0f;
    g_f->scratch.wpt[0][1] = 0.0f;
    g_f->scratch.wpt[1][0] = 0.0f;
    g_f->scratch.wpt[1][1] = 29.0f;
    lslam_associate(g_f, pt, obs, 2, (const float (*)[2])g_f->scratch.wpt, eval_euclid, NULL);
    assert_int_equal(g_f->scratch.as.decision[0], DEC_FAR);
    assert_int_equal(g_f->scratch.as.decision[1], DEC_NEW);
}

static void known_ids_bypass_geometry(void **state)
{
    (void)state;
    lslam_particle_t *pt = fresh(4.0f, 4.0f);
    g_f->prm.known_association = 1;
    const uint16_t a = lslam_lm_add(g_f, pt, 0.0f, 0.0f, 7u);
    lslam_lm_add(g_f, pt, 50.0f, 0.0f, 8u);
    g_f->scan++;
    const lslam_obs_t obs[3] = {{1, 0, 7u}, {1, 0, 9u}, {1, 0, 7u}};
    float w[3][2] = {{49.0f, 0.0f}, {0.0f, 0.0f}, {-60.0f, 0.0f}}; /* id 7 seen far from its landmark: still id 7 */
    memcpy(g_f->scratch.wpt, w, sizeof(w));
    lslam_associate(g_f, pt, obs, 3, (const float (*)[2])g_f->scratch.wpt, eval_euclid, NULL);
    assert_int_equal(g_f->scratch.as.match[0], a);
    assert_int_equal(g_f->scratch.as.decision[1], DEC_NEW);
    /* id 7 a second time in the scan, its landmark taken by the likelier first sighting: ignored,
     * never a second landmark of id 7, however far it is */
    assert_int_equal(g_f->scratch.as.decision[2], DEC_IGNORE);
}

/* known association across particles whose tables differ: the id is found in each particle's
 * own table (the search starts where the previous particle had it, and must not trust that) */
static void known_ids_are_each_particles_own(void **state)
{
    (void)state;
    lslam_particle_t *a = fresh(4.0f, 4.0f);
    g_f->prm.known_association = 1;
    lslam_particle_t *b = &g_f->particle[1];
    *b = *a;
    const uint16_t a7 = lslam_lm_add(g_f, a, 0.0f, 0.0f, 7u);
    lslam_lm_add(g_f, a, 5.0f, 0.0f, 8u);
    lslam_lm_add(g_f, b, 5.0f, 0.0f, 8u);
    const uint16_t b7 = lslam_lm_add(g_f, b, 0.0f, 0.0f, 7u);
    assert_int_not_equal(a7, b7);
    g_f->scan++;
    const lslam_obs_t obs[1] = {{1, 0, 7u}};
    float w[1][2] = {{0.0f, 0.0f}};
    memcpy(g_f->scratch.wpt, w, sizeof(w));
    lslam_associate(g_f, a, obs, 1, (const float (*)[2])g_f->scratch.wpt, eval_euclid, NULL);
    assert_int_equal(g_f->scratch.as.match[0], a7);
    lslam_associate(g_f, b, obs, 1, (const float (*)[2])g_f->scratch.wpt, eval_euclid, NULL);
    assert_int_equal(g_f->scratch.as.match[0], b7);
    assert_int_equal(b->lm[b7].id, 7u);
}

#if LSLAM_WITH_PAPER
static uint64_t g_seed = 0x2545f4914f6cdd1dull;

static double unif(void)
{
    g_seed ^= g_seed << 13;
    g_seed ^= g_seed >> 7;
    g_seed ^= g_seed << 17;
    return ((double)(g_seed >> 11) + 0.5) / 9007199254740992.0;
}

static double gauss(void)
{
    return sqrt(-2.0 * log(unif())) * cos(6.283185307179586 * unif());
}

/* lslam-paper's statistics over random states: each landmark's 4-state filter [p; theta] with a
 * random joint covariance - Cov(p, theta) asymmetric (Cov(p_x, theta_y) != Cov(p_y, theta_x)) -
 * and a random heading; one range-bearing observation at a chosen Mahalanobis distance. The
 * reference (double): y = z - (theta - p), S = P_pp + P_tt - C - C^T + G diag(sd^2, d^2 sb^2)
 * G^T; the filter's min d2, log-likelihood and decision (match / ignored / new) against it */
static void paper_distance_is_its_four_state_gaussian(void **state)
{
    (void)state;
    const float gate = 5.99f, nw = 9.21f;
    int agree = 0, decided = 0, counts[3] = {0, 0, 0};
    double worst = 0, asym = 0;
    for (int draw = 0; draw < 300; draw++) {
        lslam_filter_t *f = g_f;
        memset(f, 0, sizeof(*f));
        lslam_params_t p;
        bicycle_params(&p, LSLAM_FILTER_LSLAM_PAPER, 1);
        p.gate_chi2 = gate;
        p.new_chi2 = nw;
        p.search_radius_m = 50.0f;
        p.max_range_m = 100.0f;
        const lslam_pose_t start = {0.0f, 0.0f, 0.0f};
        assert_int_equal(lslam_init(f, &p, &start, 5), LSLAM_OK);
        const lslam_obs_t o0 = {5.0f, 0.2f, LSLAM_ID_UNKNOWN};
        assert_int_equal(lslam_control(f, 0, 0.0f, 0.0f), LSLAM_OK);
        assert_int_equal(lslam_observe(f, 0, &o0, 1, NULL), LSLAM_OK);
        assert_int_equal(lslam_control(f, 100000, 0.0f, 0.0f), LSLAM_OK);
        lslam_flush_motion(f);
        lslam_particle_t *pt = &f->particle[0];
        assert_int_equal(pt->n_lm, 1);
        /* the random state: (p, theta) jointly, the heading, the running sums */
        double A[16], Sg[16];
        for (int i = 0; i < 16; i++) A[i] = 0.4 * gauss();
        for (int i = 0; i < 4; i++)
            for (int j = 0; j < 4; j++) {
                double v = 0;
                for (int k = 0; k < 4; k++) v += A[4 * i + k] * A[4 * j + k];
                Sg[4 * i + j] = v / 4 + (i == j ? 0.01 : 0.0);
            }
        const double pos[2] = {10.0 * gauss(), 10.0 * gauss()};
        const double phi = 3.0 * (2.0 * unif() - 1.0);
        const double m[2] = {pos[0] + 8.0 * gauss(), pos[1] + 8.0 * gauss()};
        pt->pose[0] = (float)pos[0];
        pt->pose[1] = (float)pos[1];
        pt->pose[2] = (float)phi;
        pt->cum_u[0] = (float)gauss();
        pt->cum_u[1] = (float)gauss();
        pt->cum_q[0] = 0.01f;
        pt->cum_q[1] = 0.002f;
        pt->cum_q[2] = 0.02f;
        lslam_landmark_t *lm = &pt->lm[0];
        lslam_paper_lm_t *e = &pt->plm[0];
        lm->m[0] = (float)m[0];
        lm->m[1] = (float)m[1];
        lm->P[0] = (float)Sg[10];
        lm->P[1] = (float)Sg[11];
        lm->P[2] = (float)Sg[15];
        e->p[0] = (float)pos[0] - pt->cum_u[0];
        e->p[1] = (float)pos[1] - pt->cum_u[1];
        e->Ppp[0] = (float)Sg[0] - pt->cum_q[0];
        e->Ppp[1] = (float)Sg[1] - pt->cum_q[1];
        e->Ppp[2] = (float)Sg[5] - pt->cum_q[2];
        e->Ppt[0] = (float)Sg[2];
        e->Ppt[1] = (float)Sg[3];
        e->Ppt[2] = (float)Sg[6];
        e->Ppt[3] = (float)Sg[7];
        lslam_grid_move(f, pt, 0, lm->m[0], lm->m[1]);
        asym = fmax(asym, fabs(Sg[3] - Sg[6]) / sqrt(Sg[0] * Sg[10]));
        /* the state as the filter holds it */
        const double pn[2] = {(double)(e->p[0] + pt->cum_u[0]), (double)(e->p[1] + pt->cum_u[1])};
        const double Pp[3] = {(double)(e->Ppp[0] + pt->cum_q[0]), (double)(e->Ppp[1] + pt->cum_q[1]),
                              (double)(e->Ppp[2] + pt->cum_q[2])};
        const double C[4] = {(double)e->Ppt[0], (double)e->Ppt[1], (double)e->Ppt[2], (double)e->Ppt[3]};
        const double Pt[3] = {(double)lm->P[0], (double)lm->P[1], (double)lm->P[2]};
        const double mm[2] = {(double)lm->m[0], (double)lm->m[1]};
        const double ph = (double)pt->pose[2];
        /* the observation at a chosen distance: the robot-landmark part of S first */
        const double d0 = hypot(mm[0] - pn[0], mm[1] - pn[1]);
        const double sd = (double)p.sigma_range_m, sb = (double)p.sigma_bearing_rad;
        double S[3] = {Pp[0] + Pt[0] - 2 * C[0], Pp[1] + Pt[1] - C[1] - C[2], Pp[2] + Pt[2] - 2 * C[3]};
        {
            const double al = atan2(mm[1] - pn[1], mm[0] - pn[0]), c = cos(al), s = sin(al);
            const double vd = sd * sd, vt = d0 * d0 * sb * sb;
            const double Sd[3] = {S[0] + vd * c * c + vt * s * s, S[1] + (vd - vt) * c * s, S[2] + vd * s * s + vt * c * c};
            const double l0 = sqrt(Sd[0]), l1 = Sd[1] / l0, l2 = sqrt(Sd[2] - l1 * l1);
            const double a = 6.283185307179586 * unif(), r = 3.6 * unif();
            const double u0 = r * cos(a), u1 = r * sin(a);
            const double w[2] = {mm[0] - pn[0] + l0 * u0, mm[1] - pn[1] + l1 * u0 + l2 * u1};
            lslam_obs_t o = {(float)hypot(w[0], w[1]), (float)remainder(atan2(w[1], w[0]) - ph, 6.283185307179586),
                             LSLAM_ID_UNKNOWN};
            const double d = (double)o.range_m, al2 = ph + (double)o.bearing_rad, c2 = cos(al2), s2 = sin(al2);
            const double vt2 = d * d * sb * sb;
            S[0] += vd * c2 * c2 + vt2 * s2 * s2;
            S[1] += (vd - vt2) * c2 * s2;
            S[2] += vd * s2 * s2 + vt2 * c2 * c2;
            const double y[2] = {d * c2 - (mm[0] - pn[0]), d * s2 - (mm[1] - pn[1])};
            const double det = S[0] * S[2] - S[1] * S[1];
            const double d2 = (S[2] * y[0] * y[0] - 2 * S[1] * y[0] * y[1] + S[0] * y[1] * y[1]) / det;
            const double ll = -0.5 * d2 - 0.5 * log(det) - log(6.283185307179586);
            assert_int_equal(lslam_observe(f, 100000, &o, 1, NULL), LSLAM_OK);
            const lslam_assoc_t *as = &f->scratch.as;
            const int want = d2 < gate ? LSLAM_DEC_MATCH : d2 <= nw ? LSLAM_DEC_IGNORE : LSLAM_DEC_NEW;
            counts[want == LSLAM_DEC_MATCH ? 0 : want == LSLAM_DEC_IGNORE ? 1 : 2]++;
            if (fabs(d2 - gate) > 1e-3 * gate && fabs(d2 - nw) > 1e-3 * nw) {
                decided++;
                agree += as->decision[0] == want;
            }
            assert_true(isfinite((double)as->min_d2[0]));
            worst = fmax(worst, fabs((double)as->min_d2[0] - d2) / (d2 + 1e-2));
            if (want == LSLAM_DEC_MATCH) {
                assert_true(as->n_pair == 1);
                worst = fmax(worst, fabs((double)as->pair[0].ll - ll) / (fabs(ll) + 1.0));
            }
        }
    }
    print_message("  300 draws (%d match, %d ignored, %d new), decisions %d of %d, worst relative error %.2e, "
                  "|C_xy - C_yx| / sqrt(P_xx T_xx) up to %.2f\n",
                  counts[0], counts[1], counts[2], agree, decided, worst, asym);
    assert_int_equal(agree, decided);
    assert_true(counts[0] > 100 && counts[1] > 15 && counts[2] > 30);
    assert_true(worst < 5e-4);
    assert_true(asym > 0.3);
}
#endif

/* max_updates: of the matched observations a particle updates with the likeliest max_updates;
 * the rest stay matched (no duplicate landmark), do not update, and are counted */
static void max_updates_bounds_the_updates(void **state)
{
    lslam_filter_t *f = *state;
    const lslam_filter_kind_t kinds[3] = {LSLAM_FILTER_FASTSLAM1, LSLAM_FILTER_LSLAM, LSLAM_FILTER_LSLAM_PAPER};
    const double lm[5][2] = {{8, 3}, {10, -4}, {14, 6}, {18, -2}, {12, 9}};
    for (int k = 0; k < 3; k++) {
        lslam_params_t p;
        bicycle_params(&p, kinds[k], 2);
        p.max_updates = 2;
        const lslam_pose_t origin = {0.0f, 0.0f, 0.0f};
        assert_int_equal(lslam_init(f, &p, &origin, 4), LSLAM_OK);
        const double pose[3] = {0, 0, 0};
        lslam_obs_t o[5];
        for (int j = 0; j < 5; j++) o[j] = obs_of(pose, lm[j][0], lm[j][1], LSLAM_ID_UNKNOWN);
        assert_int_equal(lslam_control(f, 0, 0.0f, 0.0f), LSLAM_OK);
        assert_int_equal(lslam_observe(f, 0, o, 5, NULL), LSLAM_OK);
        lslam_landmark_est_t before[2][5];
        for (uint16_t i = 0; i < 2; i++)
            for (uint16_t j = 0; j < 5; j++) assert_int_equal(lslam_landmark_get(f, i, j, &before[i][j]), LSLAM_OK);
        o[0].range_m += 0.05f; /* residuals, so that an update moves its landmark */
        for (int j = 1; j < 5; j++) o[j].bearing_rad += 0.004f * (float)j;
        assert_int_equal(lslam_observe(f, 100000, o, 5, NULL), LSLAM_OK);
        assert_int_equal(f->cnt.matched, 2 * 5);
        assert_int_equal(f->cnt.capped, 2 * 3);
        for (uint16_t i = 0; i < 2; i++) {
            assert_int_equal(lslam_landmark_count(f, i), 5); /* no duplicates of the unused ones */
            int moved = 0;
            for (uint16_t j = 0; j < 5; j++) {
                lslam_landmark_est_t e;
                assert_int_equal(lslam_landmark_get(f, i, j, &e), LSLAM_OK);
                moved += e.P[0] != before[i][j].P[0] || e.m[0] != before[i][j].m[0];
            }
            if (kinds[k] == LSLAM_FILTER_FASTSLAM1) {
                assert_int_equal(moved, 2); /* independent landmark filters: exactly the two updated */
            } else {
                assert_true(moved >= 2); /* correlated through the robot: the others move too */
            }
        }
        p.max_updates = LSLAM_MAX_OBS + 1;
        assert_int_equal(lslam_params_check(&p, NULL), LSLAM_ERR_CONFIG);
    }
}

/* The detection model both dimensions weigh with (lslam_detection_loglik): log p per landmark
 * seen, log(1 - p) per landmark missed in view after a sighting at the previous scan, log(1 - r)
 * per one missed again (r = p when not given), exactly; nothing while off */
static void detection_loglik_is_the_detection_model(void **state)
{
    (void)state;
    assert_true(lslam_detection_loglik(0.0f, 0.0f, 7u, 5u, 3u) == 0.0f);
    assert_true(lslam_detection_loglik(0.0f, 0.3f, 7u, 5u, 3u) == 0.0f);
    assert_true(lslam_detection_loglik(-0.5f, 0.0f, 7u, 5u, 3u) == 0.0f);
    assert_true(lslam_detection_loglik(0.6f, 0.0f, 0u, 0u, 0u) == 0.0f);
    const float p = 0.6f, r = 0.25f;
    assert_float_equal(lslam_detection_loglik(p, 0.0f, 1u, 0u, 0u), logf(p), 1e-6f);
    assert_float_equal(lslam_detection_loglik(p, 0.0f, 0u, 1u, 0u), logf(1.0f - p), 1e-6f);
    assert_float_equal(lslam_detection_loglik(p, 0.0f, 0u, 0u, 1u), logf(1.0f - p), 1e-6f); /* independent */
    assert_float_equal(lslam_detection_loglik(p, 0.0f, 3u, 2u, 4u), 3.0f * logf(p) + 6.0f * logf(1.0f - p), 1e-5f);
    /* with the re-detection probability: a sighting and a first miss as before, a miss again by r */
    assert_float_equal(lslam_detection_loglik(p, r, 1u, 0u, 0u), logf(p), 1e-6f);
    assert_float_equal(lslam_detection_loglik(p, r, 0u, 1u, 0u), logf(1.0f - p), 1e-6f);
    assert_float_equal(lslam_detection_loglik(p, r, 0u, 0u, 1u), logf(1.0f - r), 1e-6f);
    assert_float_equal(lslam_detection_loglik(p, r, 3u, 2u, 4u), 3.0f * logf(p) + 2.0f * logf(1.0f - p) + 4.0f * logf(1.0f - r),
                       1e-5f);
    /* a miss costs more than a sighting above 1/2, less below it */
    assert_true(lslam_detection_loglik(0.8f, 0.0f, 0u, 1u, 0u) < lslam_detection_loglik(0.8f, 0.0f, 1u, 0u, 0u));
    assert_true(lslam_detection_loglik(0.2f, 0.0f, 0u, 1u, 0u) > lslam_detection_loglik(0.2f, 0.0f, 1u, 0u, 0u));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(max_updates_bounds_the_updates, filter_setup, filter_teardown),
        cmocka_unit_test(index_matches_brute_force),
        cmocka_unit_test(detection_loglik_is_the_detection_model),
#if LSLAM_WITH_PAPER
        cmocka_unit_test(paper_distance_is_its_four_state_gaussian),
#endif
        cmocka_unit_test(likelier_landmark_wins_and_claims_are_exclusive),
        cmocka_unit_test(gate_ignore_band_and_new),
        cmocka_unit_test(band_observations_beside_a_fresh_landmark_start_one),
        cmocka_unit_test(candidates_are_the_nearest_in_order),
        cmocka_unit_test(out_of_range_observations_are_skipped),
        cmocka_unit_test(known_ids_bypass_geometry),
        cmocka_unit_test(known_ids_are_each_particles_own),
    };
    return cmocka_run_group_tests_name("assoc", tests, setup, teardown);
}
