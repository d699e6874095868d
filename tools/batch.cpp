// Nonlinear batch smoothing (Levenberg-Marquardt over every node pose and landmark) of one lineage's
// data association: the reference "best any estimator gets from these data and this model"
// (docs/algorithm.md, section 8, "The batch reference"). Host side only (Eigen).
#include "smooth.h"
#include "geom.h"

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>

#include <cmath>
#include <cstdint>
#include <unordered_map>
#include <vector>

namespace {

struct Builder {
    std::vector<Eigen::Triplet<double>> h;
    Eigen::VectorXd g;
    double cost = 0.0;

    /* add J^T W J and J^T W r for a factor touching blocks (off[i], dim[i]) with the dense
     * Jacobian J (m x sum dims, row-major), information W (m x m), residual r */
    void add(const std::vector<size_t> &off, const std::vector<int> &dim, const Eigen::MatrixXd &J,
             const Eigen::MatrixXd &W, const Eigen::VectorXd &r)
    {
        const Eigen::MatrixXd JW = J.transpose() * W;
        const Eigen::MatrixXd A = JW * J;
        const Eigen::VectorXd b = JW * r;
        cost += r.dot(W * r);
        int ci = 0;
        for (size_t bi = 0; bi < off.size(); bi++) {
            int cj = 0;
            for (size_t bj = 0; bj < off.size(); bj++) {
                for (int a = 0; a < dim[bi]; a++) {
                    for (int c = 0; c < dim[bj]; c++) {
                        h.emplace_back(off[bi] + a, off[bj] + c, A(ci + a, cj + c));
                    }
                }
                cj += dim[bj];
            }
            for (int a = 0; a < dim[bi]; a++) {
                g((Eigen::Index)(off[bi] + a)) += b(ci + a);
            }
            ci += dim[bi];
        }
    }
};

} // namespace

extern "C" int batch_solve(size_t n_nodes, const double prior[3], const double (*odo)[3],
                           const double (*odo_cov)[9], const batch_obs_t *obs, size_t n_obs, double sr, double sb,
                           double huber, int max_iter, double (*pose)[3], batch_info_t *info)
{
    if (n_nodes == 0 || !(sr > 0.0) || !(sb > 0.0)) {
        return -1;
    }
    try {
        std::unordered_map<uint32_t, size_t> lm_index;
        std::vector<Eigen::Vector2d> lm;
        for (size_t k = 0; k < n_obs; k++) {
            if (obs[k].node >= n_nodes) {
                return -1;
            }
            if (lm_index.find(obs[k].lm) == lm_index.end()) {
                /* first sighting, from the initial pose */
                const double *p = pose[obs[k].node];
                const double a = p[2] + obs[k].bearing;
                lm_index.emplace(obs[k].lm, lm.size());
                lm.emplace_back(p[0] + obs[k].range * std::cos(a), p[1] + obs[k].range * std::sin(a));
            }
        }
        const size_t nl = lm.size();
        const size_t n = 3 * n_nodes + 2 * nl;
        std::vector<Eigen::Matrix3d> odoW(n_nodes);
        for (size_t j = 0; j + 1 < n_nodes; j++) {
            Eigen::Matrix3d C;
            for (int a = 0; a < 3; a++)
                for (int c = 0; c < 3; c++) C(a, c) = odo_cov[j][3 * a + c];
            C += 1e-8 * Eigen::Matrix3d::Identity(); /* standstill intervals: a 0.1 mm floor */
            odoW[j] = C.inverse();
            if (!odoW[j].allFinite()) {
                return -1;
            }
        }
        Eigen::Matrix2d Wz = Eigen::Matrix2d::Zero();
        Wz(0, 0) = 1.0 / (sr * sr);
        Wz(1, 1) = 1.0 / (sb * sb);
        /* the robust cost at (pose, lm) and, with B, the Gauss-Newton system J^T W J, J^T W r
         * (Huber: rho(e) = e^2 up to `huber` standard deviations, 2 k e - k^2 beyond, IRLS weight k / e) */
        size_t down = 0;
        auto evaluate = [&](const std::vector<Eigen::Vector3d> &P, const std::vector<Eigen::Vector2d> &M,
                            Builder *B) -> double {
            double cost = 0.0;
            down = 0;
            Eigen::MatrixXd J3 = Eigen::MatrixXd::Identity(3, 3);
            Eigen::MatrixXd W3 = 1e6 * Eigen::MatrixXd::Identity(3, 3);
            Eigen::VectorXd r3(3);
            r3 << P[0](0) - prior[0], P[0](1) - prior[1], geom_wrap(P[0](2) - prior[2]);
            cost += r3.dot(W3 * r3);
            if (B) B->add({0}, {3}, J3, W3, r3);
            for (size_t j = 0; j + 1 < n_nodes; j++) {
                const Eigen::Vector3d &a = P[j];
                const Eigen::Vector3d &b = P[j + 1];
                const double c = std::cos(a(2)), s = std::sin(a(2));
                const double dx = b(0) - a(0), dy = b(1) - a(1);
                Eigen::VectorXd r(3);
                r << c * dx + s * dy - odo[j][0], -s * dx + c * dy - odo[j][1], geom_wrap(b(2) - a(2) - odo[j][2]);
                cost += r.dot(odoW[j] * r);
                if (!B) continue;
                Eigen::MatrixXd J = Eigen::MatrixXd::Zero(3, 6);
                J(0, 0) = -c; J(0, 1) = -s; J(0, 2) = -s * dx + c * dy;
                J(1, 0) = s;  J(1, 1) = -c; J(1, 2) = -c * dx - s * dy;
                J(2, 2) = -1.0;
                J(0, 3) = c;  J(0, 4) = s;
                J(1, 3) = -s; J(1, 4) = c;
                J(2, 5) = 1.0;
                B->add({3 * j, 3 * (j + 1)}, {3, 3}, J, odoW[j], r);
            }
            for (size_t k = 0; k < n_obs; k++) {
                const Eigen::Vector3d &p = P[obs[k].node];
                const size_t li = lm_index[obs[k].lm];
                const double dx = M[li](0) - p(0), dy = M[li](1) - p(1);
                const double q = dx * dx + dy * dy;
                if (!(q > 1e-6)) {
                    continue;
                }
                const double d = std::sqrt(q);
                Eigen::VectorXd r(2);
                r << d - obs[k].range, geom_wrap(std::atan2(dy, dx) - p(2) - obs[k].bearing);
                const double e = std::sqrt(r.dot(Wz * r));
                double w = 1.0;
                if (huber > 0.0 && e > huber) {
                    cost += 2.0 * huber * e - huber * huber;
                    w = huber / e;
                    down++;
                } else {
                    cost += e * e;
                }
                if (!B) continue;
                Eigen::MatrixXd J(2, 5);
                J << -dx / d, -dy / d, 0.0, dx / d, dy / d, dy / q, -dx / q, -1.0, -dy / q, dx / q;
                B->add({3 * obs[k].node, 3 * n_nodes + 2 * li}, {3, 2}, J, w * Wz, r);
            }
            return cost;
        };
        std::vector<Eigen::Vector3d> P(n_nodes);
        for (size_t j = 0; j < n_nodes; j++) P[j] = Eigen::Vector3d(pose[j][0], pose[j][1], pose[j][2]);
        /* Levenberg-Marquardt: (H + lambda diag(H)) dx = -g, a step kept only when the cost falls */
        Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt;
        bool analysed = false;
        double lambda = 1e-6;
        double cost = evaluate(P, lm, nullptr);
        int it = 0;
        for (; it < max_iter; it++) {
            Builder B;
            B.g = Eigen::VectorXd::Zero((Eigen::Index)n);
            B.h.reserve(9 * 5 * n_nodes + 25 * n_obs);
            evaluate(P, lm, &B);
            Eigen::SparseMatrix<double> H((Eigen::Index)n, (Eigen::Index)n);
            H.setFromTriplets(B.h.begin(), B.h.end());
            const Eigen::VectorXd diag = H.diagonal();
            bool stepped = false;
            double mx = 0.0;
            double gain = 0.0;
            for (int tries = 0; tries < 10 && !stepped; tries++) {
                Eigen::SparseMatrix<double> A = H;
                for (Eigen::Index i = 0; i < (Eigen::Index)n; i++) A.coeffRef(i, i) += lambda * diag(i);
                if (!analysed) {
                    ldlt.analyzePattern(A);
                    analysed = true;
                }
                ldlt.factorize(A);
                if (ldlt.info() != Eigen::Success) {
                    lambda *= 10.0;
                    continue;
                }
                const Eigen::VectorXd dx = ldlt.solve(-B.g);
                if (!dx.allFinite()) {
                    lambda *= 10.0;
                    continue;
                }
                std::vector<Eigen::Vector3d> P2 = P;
                std::vector<Eigen::Vector2d> M2 = lm;
                mx = 0.0;
                for (size_t j = 0; j < n_nodes; j++) {
                    P2[j] += dx.segment<3>((Eigen::Index)(3 * j));
                    P2[j](2) = geom_wrap(P2[j](2));
                    mx = std::max(mx, dx.segment<3>((Eigen::Index)(3 * j)).cwiseAbs().maxCoeff());
                }
                for (size_t l = 0; l < nl; l++) M2[l] += dx.segment<2>((Eigen::Index)(3 * n_nodes + 2 * l));
                const double c2 = evaluate(P2, M2, nullptr);
                if (c2 <= cost) {
                    P.swap(P2);
                    lm.swap(M2);
                    gain = cost - c2;
                    cost = c2;
                    lambda = std::max(lambda / 10.0, 1e-9);
                    stepped = true;
                } else {
                    lambda *= 10.0;
                }
            }
            /* stop: no step lowers the cost, the steps are below 0.1 mm, or the cost falls by less
             * than 1e-6 of itself (Huber re-weighting converges linearly; the positions then move
             * by millimetres) */
            if (!stepped || mx < 1e-4 || gain < 1e-6 * cost) {
                it++;
                break;
            }
        }
        evaluate(P, lm, nullptr); /* `down` at the solution */
        for (size_t j = 0; j < n_nodes; j++) {
            pose[j][0] = P[j](0);
            pose[j][1] = P[j](1);
            pose[j][2] = P[j](2);
        }
        if (info != nullptr) {
            info->iterations = it;
            info->landmarks = nl;
            info->cost = cost;
            info->downweighted = down;
        }
        return 0;
    } catch (...) {
        return -1;
    }
}
