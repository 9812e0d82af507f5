#include "pkg/loading/PeriodicMeasures.hpp"

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactModel.hpp"
#include "pkg/loading/DieMeasures.hpp"

namespace compacta {

PeriodicMeasures measurePeriodic(const Scene& scene) {
    if (!scene.cell) throw InputError("the scene has no periodic cell");
    const ContactModel& model = contactModelOf(scene);
    PeriodicMeasures m;
    m.volume = scene.cell->volume();
    m.packingFraction = solidVolume(scene) / m.volume;
    for (const PairContact& c : scene.pairContacts) {
        const double ri = scene.spheres[c.i].radius, rj = scene.spheres[c.j].radius;
        const double distance = ri + rj - c.overlap;
        m.stress += (c.force * distance) * (c.normal * c.normal.transpose());
        m.energy += model.pair(ri, rj).energy(c.overlap);
        ++m.contacts;
    }
    m.stress /= m.volume;
    m.pressure = m.stress.trace() / 3.0;
    return m;
}

}  // namespace compacta
