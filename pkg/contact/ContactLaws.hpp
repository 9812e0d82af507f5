#pragma once
#include "pkg/contact/ElasticUnloading.hpp"
#include "pkg/contact/LawParameter.hpp"
#include "pkg/contact/PowerLaw.hpp"

#include "pkg/contact/HertzElastic.hpp"
#include "pkg/contact/HookeElastic.hpp"
#include "pkg/contact/StorakersPlastic.hpp"

#include <map>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <variant>
#include <vector>

namespace compacta {

// The registry of contact laws: every place that names, records, rebuilds, scales or binds a law goes through
// here (the recorder, EnergyModel, the Python bindings and, through _compacta.contact_laws(), compacta.laws).
// A law is a class with
//   struct Params                       its numbers, with their defaults;
//   static constexpr const char* name   the registry's name ("hertz": --law, /parameters@law);
//   static constexpr const char* typeName, summary   its Python class and docstring;
//   static const std::vector<LawField<Params>>& fields()   every Params field declared (LawParameter.hpp);
//   explicit Law(Params)                checks them (checkFields); a law with elastic unloading takes
//                                       (Params, std::optional<ElasticUnloading>) and has unloading();
//   const Params& params() const;
//   PowerLaw pair(double ri, double rj) const   its law for a pair of radii (walls: ContactModel::wall);
//   double hardeningExponent() const    m of F ~ a^(2 + 1/m), for SPEC 5's force distributions (+inf for F ~ a^2).
// Registering it is one more alternative here (doc/architecture.md, "A new contact law").
using ContactLaw = std::variant<HertzElastic, StorakersPlastic, HookeElastic>;

// A law keeps history when its class has unloading() (StorakersPlastic's optional ElasticUnloading).
template <class Law, class = void>
struct HasUnloading : std::false_type {};
template <class Law>
struct HasUnloading<Law, std::void_t<decltype(std::declval<const Law&>().unloading())>> : std::true_type {};

// The description of one registered law, for the bindings (_compacta.contact_laws()) and the messages.
struct LawDescription {
    std::string name;
    std::string typeName;
    std::string summary;
    std::vector<LawParameter> parameters;  // in declaration order; the first stiffness one is its scale
    bool unloading = false;                // takes unloading=ElasticUnloading(...)
};

// Every registered law, in registration order.
const std::vector<LawDescription>& contactLaws();

std::string lawName(const ContactLaw& law);
// (keyword, value) of each declared parameter, in declaration order.
std::vector<std::pair<std::string, double>> lawValues(const ContactLaw& law);
// (attribute, value) the recorder writes to /parameters: the declared parameters, and the unloading's if set.
std::vector<std::pair<std::string, double>> lawAttributes(const ContactLaw& law);
// The law's elastic unloading, if it has one.
std::optional<ElasticUnloading> unloadingOf(const ContactLaw& law);
// The law `name` from values by keyword (a declared parameter left out takes its default); an InputError names
// an unknown law (and lists the known ones), a keyword the law does not declare, or an unloading given to a
// law without one.
ContactLaw makeLaw(const std::string& name, const std::map<std::string, double>& values,
                   const std::optional<ElasticUnloading>& unloading = std::nullopt);
// The law's stiffness scale: its first stiffness parameter (E, kappa, ...). Forces are proportional to it.
double stiffnessOf(const ContactLaw& law);
// The law with every stiffness parameter (an unloading's E too) divided by unit: scaledLaw(law, stiffnessOf(law))
// is the unit-stiffness law the solvers see (stiffness exactly 1).
ContactLaw scaledLaw(const ContactLaw& law, double unit);
double hardeningExponentOf(const ContactLaw& law);

// The declared parameters of one law class, defaults included.
template <class Params>
std::vector<LawParameter> parametersOf(const std::vector<LawField<Params>>& fields) {
    std::vector<LawParameter> out;
    for (const auto& f : fields) out.push_back(f.parameter);
    return out;
}

// Law(p) or Law(p, unloading); an InputError when a law without an unloading branch is given one.
template <class Law>
Law constructLaw(const typename Law::Params& p, const std::optional<ElasticUnloading>& unloading) {
    if constexpr (HasUnloading<Law>::value) {
        return Law(p, unloading);
    } else {
        if (unloading) throw InputError(std::string(Law::typeName) + " has no elastic unloading branch");
        return Law(p);
    }
}

}  // namespace compacta
