/* The particle machinery shared by every filter: see pf.h. */
#include <math.h>

#include "pf.h"

void lslam_pf_reset(lslam_pf_t *pf, uint16_t n)
{
    pf->n = n;
    for (uint16_t i = 0; i < n; i++) {
        pf->logw[i] = 0.0f;
        pf->parent[i] = i;
    }
}

float lslam_pf_normalise(lslam_pf_t *pf, int *all_faulted)
{
    const uint16_t np = pf->n;
    float mx = -INFINITY;
    for (uint16_t i = 0; i < np; i++) {
        if (pf->logw[i] > mx) {
            mx = pf->logw[i];
        }
    }
    *all_faulted = 0;
    if (!(mx > -INFINITY)) { /* nothing to prefer */
        *all_faulted = 1;
        mx = 0.0f;
        for (uint16_t i = 0; i < np; i++) {
            pf->logw[i] = 0.0f;
        }
    }
    float s1 = 0.0f;
    float s2 = 0.0f;
    for (uint16_t i = 0; i < np; i++) {
        pf->logw[i] -= mx;
        const float w = expf(pf->logw[i]);
        pf->w[i] = w;
        s1 += w;
        s2 += w * w;
    }
    return (s1 * s1) / s2;
}

void lslam_pf_resample(lslam_pf_t *pf, lslam_rng_t *rng, lslam_pf_copy_fn copy, void *ctx)
{
    const uint16_t np = pf->n;
    float total = 0.0f;
    for (uint16_t i = 0; i < np; i++) {
        total += pf->w[i];
    }
    const float step = total / (float)np;
    float u = lslam_rng_uniform(rng) * step;
    float cum = 0.0f;
    uint16_t drawn = 0;
    for (uint16_t i = 0; i < np; i++) {
        cum += pf->w[i];
        uint16_t c = 0;
        while (drawn < np && u < cum) {
            c++;
            drawn++;
            u += step;
        }
        pf->copies[i] = c;
    }
    /* rounding may leave the last draws unassigned: give them to the heaviest particle */
    if (drawn < np) {
        uint16_t best = 0;
        for (uint16_t i = 1; i < np; i++) {
            if (pf->w[i] > pf->w[best]) {
                best = i;
            }
        }
        pf->copies[best] = (uint16_t)(pf->copies[best] + (np - drawn));
    }
    uint16_t hole = 0;
    for (uint16_t i = 0; i < np; i++) {
        while (pf->copies[i] > 1u) {
            while (pf->copies[hole] != 0u) {
                hole++;
            }
            copy(ctx, hole, i);
            pf->parent[hole] = i;
            pf->copies[hole] = 1u;
            pf->copies[i]--;
        }
    }
    for (uint16_t i = 0; i < np; i++) {
        pf->logw[i] = 0.0f;
    }
}

float lslam_pf_max_logw(const lslam_pf_t *pf)
{
    float lmax = -INFINITY;
    for (uint16_t i = 0; i < pf->n; i++) {
        lmax = fmaxf(lmax, pf->logw[i]);
    }
    return lmax > -INFINITY ? lmax : 0.0f;
}

uint16_t lslam_pf_best(const lslam_pf_t *pf)
{
    uint16_t best = 0;
    for (uint16_t i = 1; i < pf->n; i++) {
        if (pf->logw[i] > pf->logw[best]) {
            best = i;
        }
    }
    return best;
}
