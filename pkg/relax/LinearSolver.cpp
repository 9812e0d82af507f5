#include "pkg/relax/LinearSolver.hpp"

#include "core/Errors.hpp"

#include <Eigen/CholmodSupport>
#include <Eigen/IterativeLinearSolvers>

namespace compacta {

using SparseMatrix = Eigen::SparseMatrix<double>;

struct LinearSolver::Backend {
    // Supernodal: dense BLAS-3 kernels on the supernodes, ~5x faster than the simplicial factorization at
    // 6k spheres with OpenBLAS (studies/performance.md).
    Eigen::CholmodSupernodalLLT<SparseMatrix, Eigen::Lower> cholmod;
    Eigen::ConjugateGradient<SparseMatrix, Eigen::Lower, Eigen::IncompleteCholesky<double, Eigen::Lower>> cg;
    SparseMatrix shifted;
};

LinearSolver::Kind LinearSolver::parseKind(const std::string& name) {
    if (name == "cholmod") return Kind::Cholmod;
    if (name == "cg") return Kind::ConjugateGradient;
    throw InputError("unknown linear solver '" + name + "': choose 'cholmod' or 'cg'");
}

std::string LinearSolver::kindName(Kind kind) { return kind == Kind::Cholmod ? "cholmod" : "cg"; }

LinearSolver::LinearSolver(Kind kind) : kind_(kind), backend_(std::make_unique<Backend>()) {
    // An indefinite matrix is an expected outcome here (it raises the shift), not something to print.
    backend_->cholmod.cholmod().print = 0;
    backend_->cg.setTolerance(1e-10);
    backend_->cg.setMaxIterations(2000);
}

LinearSolver::~LinearSolver() = default;

void LinearSolver::analyze(const SparseMatrix& lower, long patternVersion) {
    if (kind_ == Kind::Cholmod) backend_->cholmod.analyzePattern(lower);
    analyzedPattern_ = patternVersion;
}

namespace {
void shiftDiagonal(SparseMatrix& m, const std::vector<int>& diagonal, double shift) {
    double* v = m.valuePtr();
    for (int d : diagonal) v[d] += shift;
}
}  // namespace

bool LinearSolver::factorize(SparseMatrix& lower, const std::vector<int>& diagonal, double shift) {
    if (kind_ == Kind::Cholmod) {
        // Shift in place and undo: the caller keeps the unshifted Hessian for its quadratic model.
        shiftDiagonal(lower, diagonal, shift);
        backend_->cholmod.factorize(lower);
        shiftDiagonal(lower, diagonal, -shift);
        return backend_->cholmod.info() == Eigen::Success;
    }
    // CG multiplies by the matrix it was given, so it keeps a shifted copy.
    backend_->shifted = lower;
    shiftDiagonal(backend_->shifted, diagonal, shift);
    const double* v = backend_->shifted.valuePtr();
    for (int d : diagonal)
        if (!(v[d] > 0.0)) return false;  // a non-positive pivot already proves indefiniteness
    backend_->cg.compute(backend_->shifted);
    return backend_->cg.info() == Eigen::Success;
}

bool LinearSolver::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x) {
    if (kind_ == Kind::Cholmod) {
        x = backend_->cholmod.solve(b);
        lastIterations_ = 1;
        if (backend_->cholmod.info() != Eigen::Success) return false;
    } else {
        x = backend_->cg.solve(b);
        lastIterations_ = backend_->cg.iterations();
        if (backend_->cg.info() != Eigen::Success) return false;
    }
    return x.allFinite();
}

}  // namespace compacta
