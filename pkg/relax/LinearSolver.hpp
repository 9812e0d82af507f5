#pragma once
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>
#include <string>

namespace compacta {

// Solves (H + shift I) p = b for the lower-triangle-stored sparse Hessian H of the relaxation. The direct
// backend (CHOLMOD supernodal Cholesky) analyses the pattern once per collider rebuild and refactors per
// iteration; it reports failure when the shifted matrix is not positive definite, which is how the solver
// learns to raise the Levenberg-Marquardt shift. The iterative backend (CG with incomplete Cholesky) is the
// memory-light alternative.
class LinearSolver {
public:
    enum class Kind { Cholmod, ConjugateGradient };
    static Kind parseKind(const std::string& name);
    static std::string kindName(Kind kind);

    explicit LinearSolver(Kind kind);
    ~LinearSolver();
    LinearSolver(const LinearSolver&) = delete;
    LinearSolver& operator=(const LinearSolver&) = delete;

    // Prepares for matrices of this pattern (pattern version changes when the collider rebuilds).
    void analyze(const Eigen::SparseMatrix<double>& lower, long patternVersion);
    // Factorizes lower + shift on the diagonal; false if not positive definite (or numerically unsound).
    bool factorize(Eigen::SparseMatrix<double>& lower, const std::vector<int>& diagonal, double shift);
    // Solves with the last factorization; returns false if the solve failed or gave non-finite values.
    bool solve(const Eigen::VectorXd& b, Eigen::VectorXd& x);
    long lastIterations() const { return lastIterations_; }
    Kind kind() const { return kind_; }
    long analyzedPattern() const { return analyzedPattern_; }

private:
    struct Backend;
    Kind kind_;
    std::unique_ptr<Backend> backend_;
    long analyzedPattern_ = -1;
    long lastIterations_ = 0;
};

}  // namespace compacta
