#include "pkg/contact/ContactEvaluation.hpp"

#include "core/Scene.hpp"
#include "pkg/contact/ContactModel.hpp"

namespace compacta {

void evaluateContacts(Scene& scene) {
    const ContactModel& model = contactModelOf(scene);
    scene.pairContacts.clear();
    scene.wallContacts.clear();
    for (std::size_t k = 0; k < scene.candidates.size(); ++k) {
        const CandidatePair& c = scene.candidates[k];
        const Sphere& a = scene.spheres[c.i];
        const Sphere& b = scene.spheres[c.j];
        Eigen::Vector3d d = b.position - a.position;
        if (scene.cell) d += scene.cell->translation(scene.candidateImages[k]);  // the collider's image of j
        const double dist = d.norm();
        const double overlap = a.radius + b.radius - dist;
        if (overlap <= 0.0 || dist <= 0.0) continue;
        const PowerLaw law = model.pair(a.radius, b.radius);
        scene.pairContacts.push_back({c.i, c.j, overlap, law.force(overlap), d / dist});
    }
    for (const WallCandidate& c : scene.wallCandidates) {
        const Sphere& s = scene.spheres[c.particle];
        const Wall& wall = scene.walls[c.wall];
        const WallGap g = wallGap(wall, s.position);
        const double delta = s.radius - g.gap;
        if (delta <= 0.0) continue;
        const PowerLaw law = model.wall(s.radius, wall);
        scene.wallContacts.push_back({c.particle, c.wall, delta, law.force(2.0 * delta), g.normal});
    }
    scene.contactsStep = scene.step();
}

void ensureContactsEvaluated(Scene& scene) {
    if (scene.contactsStep != scene.step()) evaluateContacts(scene);
}

}  // namespace compacta
