// The sparse least-squares solve of tools/smooth.h with Eigen (host side only).
#include "smooth.h"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <unordered_map>
#include <vector>

namespace {

/* information of a 2x2 covariance {xx, xy, yy}, with a floor on the diagonal so that a
 * standstill interval (zero process noise) stays solvable: 1e-8 m^2, a 0.1 mm std */
bool info2(const double C[3], double W[3])
{
    const double a = C[0] + 1e-8;
    const double b = C[1];
    const double c = C[2] + 1e-8;
    const double det = a * c - b * b;
    if (!(det > 0.0)) {
        return false;
    }
    W[0] = c / det;
    W[1] = -b / det;
    W[2] = a / det;
    return true;
}

void add_block(std::vector<Eigen::Triplet<double>> &h, size_t r, size_t c, const double W[3], double sign)
{
    h.emplace_back(r, c, sign * W[0]);
    h.emplace_back(r, c + 1, sign * W[1]);
    h.emplace_back(r + 1, c, sign * W[1]);
    h.emplace_back(r + 1, c + 1, sign * W[2]);
}

void add_vec(Eigen::VectorXd &b, size_t r, const double W[3], const double v[2], double sign)
{
    b(r) += sign * (W[0] * v[0] + W[1] * v[1]);
    b(r + 1) += sign * (W[1] * v[0] + W[2] * v[1]);
}

} // namespace

extern "C" int smooth_solve(size_t n_nodes, const double prior[2], double prior_var, const double (*U)[2],
                            const double (*Q)[3], const smooth_obs_t *obs, size_t n_obs, double (*p)[2],
                            size_t *n_lm)
{
    if (n_nodes == 0 || !(prior_var > 0.0)) {
        return -1;
    }
    try {
        std::unordered_map<uint32_t, size_t> lm_index;
        lm_index.reserve(n_obs);
        for (size_t k = 0; k < n_obs; k++) {
            if (obs[k].node >= n_nodes) {
                return -1;
            }
            lm_index.emplace(obs[k].lm, lm_index.size());
        }
        const size_t n = 2 * (n_nodes + lm_index.size());
        std::vector<Eigen::Triplet<double>> h;
        h.reserve(8 * n_nodes + 16 * n_obs + 4);
        Eigen::VectorXd b = Eigen::VectorXd::Zero((Eigen::Index)n);
        const double W0[3] = {1.0 / prior_var, 0.0, 1.0 / prior_var};
        add_block(h, 0, 0, W0, 1.0);
        add_vec(b, 0, W0, prior, 1.0);
        for (size_t j = 0; j + 1 < n_nodes; j++) {
            double W[3];
            if (!info2(Q[j], W)) {
                return -1;
            }
            const size_t r0 = 2 * j;
            const size_t r1 = 2 * (j + 1);
            add_block(h, r0, r0, W, 1.0);
            add_block(h, r1, r1, W, 1.0);
            add_block(h, r0, r1, W, -1.0);
            add_block(h, r1, r0, W, -1.0);
            add_vec(b, r0, W, U[j], -1.0);
            add_vec(b, r1, W, U[j], 1.0);
        }
        for (size_t k = 0; k < n_obs; k++) {
            double W[3];
            if (!info2(obs[k].R, W)) {
                return -1;
            }
            const size_t rp = 2 * obs[k].node;
            const size_t rm = 2 * (n_nodes + lm_index[obs[k].lm]);
            add_block(h, rp, rp, W, 1.0);
            add_block(h, rm, rm, W, 1.0);
            add_block(h, rp, rm, W, -1.0);
            add_block(h, rm, rp, W, -1.0);
            add_vec(b, rp, W, obs[k].z, -1.0);
            add_vec(b, rm, W, obs[k].z, 1.0);
        }
        Eigen::SparseMatrix<double> H((Eigen::Index)n, (Eigen::Index)n);
        H.setFromTriplets(h.begin(), h.end());
        Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(H);
        if (ldlt.info() != Eigen::Success) {
            return -1;
        }
        const Eigen::VectorXd x = ldlt.solve(b);
        if (ldlt.info() != Eigen::Success || !x.allFinite()) {
            return -1;
        }
        for (size_t j = 0; j < n_nodes; j++) {
            p[j][0] = x((Eigen::Index)(2 * j));
            p[j][1] = x((Eigen::Index)(2 * j + 1));
        }
        if (n_lm != nullptr) {
            *n_lm = lm_index.size();
        }
        return 0;
    } catch (...) {
        return -1;
    }
}
