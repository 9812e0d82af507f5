#pragma once

namespace compacta {

class Scene;

// Fills Scene::pairContacts and Scene::wallContacts from the collider's candidates and the scene's
// contact law, for the current positions: every candidate with positive overlap becomes a contact.
void evaluateContacts(Scene& scene);

// The same, only if the lists do not already describe the current step.
void ensureContactsEvaluated(Scene& scene);

}  // namespace compacta
