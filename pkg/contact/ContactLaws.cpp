#include "pkg/contact/ContactLaws.hpp"

#include "core/Errors.hpp"

namespace compacta {

namespace {
template <class Law>
LawDescription describe() {
    return {Law::name, Law::typeName, Law::summary, parametersOf(Law::fields()), HasUnloading<Law>::value};
}

template <std::size_t... I>
std::vector<LawDescription> describeAll(std::index_sequence<I...>) {
    return {describe<std::variant_alternative_t<I, ContactLaw>>()...};
}

std::string knownNames() {
    std::string names;
    for (const auto& d : contactLaws()) names += (names.empty() ? "'" : ", '") + d.name + "'";
    return names;
}

// Params from values by keyword, the declared defaults for the rest.
template <class Law>
typename Law::Params paramsFrom(const std::map<std::string, double>& values) {
    typename Law::Params p;
    std::size_t used = 0;
    for (const auto& f : Law::fields()) {
        const auto it = values.find(f.parameter.keyword);
        if (it == values.end()) continue;
        p.*f.value = it->second;
        ++used;
    }
    if (used != values.size()) {
        for (const auto& [keyword, value] : values) {
            bool declared = false;
            for (const auto& f : Law::fields()) declared = declared || f.parameter.keyword == keyword;
            if (!declared) throw InputError(std::string(Law::typeName) + " has no parameter '" + keyword + "'");
        }
    }
    return p;
}

template <std::size_t I = 0>
ContactLaw makeByName(const std::string& name, const std::map<std::string, double>& values,
                      const std::optional<ElasticUnloading>& unloading) {
    if constexpr (I == std::variant_size_v<ContactLaw>) {
        throw InputError("unknown contact law '" + name + "' (known: " + knownNames() + ")");
    } else {
        using Law = std::variant_alternative_t<I, ContactLaw>;
        if (name == Law::name) return constructLaw<Law>(paramsFrom<Law>(values), unloading);
        return makeByName<I + 1>(name, values, unloading);
    }
}

template <class Params>
void appendValues(const std::vector<LawField<Params>>& fields, const Params& p, bool attributes,
                  std::vector<std::pair<std::string, double>>& out) {
    for (const auto& f : fields) out.emplace_back(attributes ? f.parameter.attribute : f.parameter.keyword, p.*f.value);
}

template <class Params>
Params divideStiffnesses(const std::vector<LawField<Params>>& fields, Params p, double unit) {
    for (const auto& f : fields)
        if (f.parameter.stiffness) p.*f.value /= unit;
    return p;
}
}  // namespace

const std::vector<LawDescription>& contactLaws() {
    static const std::vector<LawDescription> laws =
        describeAll(std::make_index_sequence<std::variant_size_v<ContactLaw>>{});
    return laws;
}

std::string lawName(const ContactLaw& law) {
    return std::visit([](const auto& l) { return std::string(l.name); }, law);
}

std::vector<std::pair<std::string, double>> lawValues(const ContactLaw& law) {
    std::vector<std::pair<std::string, double>> out;
    std::visit([&](const auto& l) { appendValues(l.fields(), l.params(), false, out); }, law);
    return out;
}

std::optional<ElasticUnloading> unloadingOf(const ContactLaw& law) {
    return std::visit(
        [](const auto& l) -> std::optional<ElasticUnloading> {
            if constexpr (HasUnloading<std::decay_t<decltype(l)>>::value) {
                return l.unloading();
            } else {
                return std::nullopt;
            }
        },
        law);
}

std::vector<std::pair<std::string, double>> lawAttributes(const ContactLaw& law) {
    std::vector<std::pair<std::string, double>> out;
    std::visit([&](const auto& l) { appendValues(l.fields(), l.params(), true, out); }, law);
    if (const auto u = unloadingOf(law)) appendValues(ElasticUnloading::fields(), u->params(), true, out);
    return out;
}

ContactLaw makeLaw(const std::string& name, const std::map<std::string, double>& values,
                   const std::optional<ElasticUnloading>& unloading) {
    return makeByName(name, values, unloading);
}

double stiffnessOf(const ContactLaw& law) {
    return std::visit(
        [](const auto& l) {
            for (const auto& f : l.fields())
                if (f.parameter.stiffness) return l.params().*f.value;
            throw CompactaError(std::string(l.typeName) + " declares no stiffness parameter");
        },
        law);
}

ContactLaw scaledLaw(const ContactLaw& law, double unit) {
    std::optional<ElasticUnloading> unloading = unloadingOf(law);
    if (unloading)  // E in units of the law's stiffness: both scaled together cancel
        unloading = ElasticUnloading(divideStiffnesses(ElasticUnloading::fields(), unloading->params(), unit));
    return std::visit(
        [&](const auto& l) -> ContactLaw {
            using Law = std::decay_t<decltype(l)>;
            return constructLaw<Law>(divideStiffnesses(Law::fields(), l.params(), unit), unloading);
        },
        law);
}

double hardeningExponentOf(const ContactLaw& law) {
    return std::visit([](const auto& l) { return l.hardeningExponent(); }, law);
}

}  // namespace compacta
