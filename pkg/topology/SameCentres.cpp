#include "pkg/topology/SameCentres.hpp"

#include <functional>
#include <unordered_map>

namespace compacta {

namespace {
struct PointKey {
    double x, y, z;
    bool operator==(const PointKey& o) const { return x == o.x && y == o.y && z == o.z; }
};
struct PointKeyHash {
    // std::hash<double> gives 0 and -0 one hash, as operator== makes them one key.
    std::size_t operator()(const PointKey& k) const {
        const std::hash<double> h;
        return h(k.x) ^ (h(k.y) * 31u) ^ (h(k.z) * 131u);
    }
};
}  // namespace

std::vector<int> sameCentreAs(const std::vector<Sphere>& spheres) {
    const int n = static_cast<int>(spheres.size());
    std::vector<int> earlier(n, -1);
    std::unordered_map<PointKey, int, PointKeyHash> seen;
    seen.reserve(n);
    for (int i = 0; i < n; ++i) {
        const auto& p = spheres[i].position;
        const auto [it, fresh] = seen.emplace(PointKey{p.x(), p.y(), p.z()}, i);
        if (!fresh) earlier[i] = it->second;
    }
    return earlier;
}

}  // namespace compacta
