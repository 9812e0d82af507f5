#include "pkg/record/Hdf5Recorder.hpp"

#include "core/Errors.hpp"
#include "core/Scene.hpp"
#include "pkg/contact/ContactEvaluation.hpp"
#include "pkg/contact/ContactModel.hpp"
#include "pkg/loading/DieMeasures.hpp"
#include "pkg/record/Hdf5File.hpp"
#include "pkg/record/Hdf5Series.hpp"

#include <algorithm>

namespace compacta {

namespace {
constexpr long kFormatVersion = 1;
using Type = Hdf5Series::Type;

// An observable: one value per record in /observables/<name>/{step,value}.
struct Observable {
    std::string name;
    std::string unit;
};

const std::vector<Observable>& punchObservables() {
    static const std::vector<Observable> list{
        {"density", "1"},          {"solid_fraction", "1"},   {"punch_gap", "m"},
        {"upper_punch_z", "m"},    {"lower_punch_z", "m"},    {"sigma_upper", "Pa"},
        {"sigma_lower", "Pa"},     {"die_radial_force", "N"}, {"die_pressure", "Pa"}};
    return list;
}

const std::vector<Observable>& solverObservables() {
    static const std::vector<Observable> list{
        {"residual", "1"},          {"mean_force", "N"},         {"converged", "1"},
        {"jammed", "1"},            {"iterations", "1"},         {"energy_evaluations", "1"},
        {"collider_rebuilds", "1"}, {"solve_seconds", "s"},      {"assembly_seconds", "s"},
        {"factor_seconds", "s"},    {"linear_solve_seconds", "s"}, {"collider_seconds", "s"},
        {"max_overlap_ratio", "1"}, {"step_retries", "1"}, {"fire_iterations", "1"},
        {"linear_solves", "1"},     {"cg_iterations", "1"}};
    return list;
}

std::vector<double> punchValues(const DieMeasures& m) {
    return {m.density, m.solidFraction, m.punchGap, m.upperZ, m.lowerZ,
            m.sigmaUpper, m.sigmaLower, m.dieRadialForce, m.diePressure};
}

std::vector<double> solverValues(const RelaxationStats& s, int retries) {
    return {s.residual, s.meanForce, s.converged ? 1.0 : 0.0, s.jammed ? 1.0 : 0.0,
            double(s.iterations), double(s.energyEvaluations), double(s.colliderRebuilds), s.seconds,
            s.assemblySeconds, s.factorSeconds, s.solveSeconds, s.colliderSeconds, s.maxOverlapRatio,
            double(retries), double(s.fireIterations), double(s.linearSolves), double(s.cgIterations)};
}

// The columns of one contact list: record offsets plus one series per column.
struct ContactSeries {
    Hdf5Series step, start, count, first, second, overlap, force, radius, normal;
    std::unique_ptr<Hdf5Series> delta;       // walls only
    std::unique_ptr<Hdf5Series> maxOverlap;  // laws with history only

    ContactSeries(Hdf5File& f, const std::string& g, bool isWall, bool history)
        : step(f, g + "/step", Type::Int64, {}, "1", 1024),
          start(f, g + "/start", Type::Int64, {}, "1", 1024),
          count(f, g + "/count", Type::Int64, {}, "1", 1024),
          first(f, g + (isWall ? "/particle" : "/i"), Type::Int32, {}, "1", 1 << 16),
          second(f, g + (isWall ? "/wall" : "/j"), Type::Int32, {}, "1", 1 << 16),
          overlap(f, g + "/overlap", Type::Float64, {}, "m", 1 << 16),
          force(f, g + "/force", Type::Float64, {}, "N", 1 << 16),
          radius(f, g + "/contact_radius", Type::Float64, {}, "m", 1 << 16),
          normal(f, g + "/normal", Type::Float64, {3}, "1", 1 << 15) {
        if (isWall) delta = std::make_unique<Hdf5Series>(f, g + "/delta", Type::Float64, std::vector<hsize_t>{}, "m", 1 << 16);
        if (history)
            maxOverlap = std::make_unique<Hdf5Series>(f, g + "/" + Hdf5Recorder::historyColumn, Type::Float64,
                                                      std::vector<hsize_t>{}, "m", 1 << 16);
    }
};
}  // namespace

struct Hdf5Recorder::Output {
    Hdf5File file;
    std::vector<Hdf5Series> punchSteps, punchValues, solverSteps, solverValues;
    std::unique_ptr<Hdf5Series> positionStep, positionValue;
    std::unique_ptr<Hdf5Series> boxStep, boxValue;  // periodic scenes: the cell lengths with the positions
    std::unique_ptr<ContactSeries> pairs, walls;
    std::size_t particles = 0;
    explicit Output(Hdf5File f) : file(std::move(f)) {}
};

const std::vector<std::string>& Hdf5Recorder::knownFields() {
    static const std::vector<std::string> fields{"positions", "contacts", "walls", "punch", "solver"};
    return fields;
}

Hdf5Recorder::Hdf5Recorder(Params p, std::string label, Trigger when)
    : Engine(std::move(label), when), params_(std::move(p)) {
    if (params_.path.empty()) throw InputError("Hdf5Recorder: give an output path");
    for (const auto& f : params_.fields)
        if (std::find(knownFields().begin(), knownFields().end(), f) == knownFields().end())
            throw InputError("Hdf5Recorder: unknown field '" + f +
                             "' (known: positions, contacts, walls, punch, solver)");
}

Hdf5Recorder::~Hdf5Recorder() = default;

void Hdf5Recorder::close() { out_.reset(); }

bool Hdf5Recorder::wants(const std::string& field) const {
    return std::find(params_.fields.begin(), params_.fields.end(), field) != params_.fields.end();
}

namespace {
void writeLawAttributes(Hdf5File& f, const Scene& scene) {
    const auto* model = std::any_cast<ContactModel>(&scene.contactModel);
    if (!model) {
        f.setAttribute("/parameters", "law", std::string("none"));
        return;
    }
    f.setAttribute("/parameters", "law", model->lawName());
    // Every declared parameter (the unloading's too), under the attribute names compacta.laws reads back.
    for (const auto& [attribute, value] : lawAttributes(model->law)) f.setAttribute("/parameters", attribute, value);
    if (unloadingOf(model->law)) f.setAttribute("/parameters", "unloading", std::string("elastic"));
    f.setAttribute("/parameters", "die_wall", std::string(model->dieCurvature ? "curved" : "flat"));
}

Hdf5Series makeObservable(Hdf5File& f, const Observable& o, bool stepSeries) {
    const std::string g = "/observables/" + o.name;
    if (stepSeries) {
        f.createGroup(g);
        return Hdf5Series(f, g + "/step", Type::Int64, {}, "1", 256);
    }
    return Hdf5Series(f, g + "/value", Type::Float64, {}, o.unit, 256);
}
}  // namespace

void Hdf5Recorder::writeHeader(Hdf5File& f, const Scene& scene) const {
    f.createGroup("/h5md");
    f.setAttribute("/h5md", "version", std::vector<long>{1, 1});
    f.createGroup("/h5md/creator");
    f.setAttribute("/h5md/creator", "name", std::string("compacta"));
    f.setAttribute("/h5md/creator", "version", std::string("0.1.0"));
    f.createGroup("/compacta");
    f.setAttribute("/compacta", "format", std::string("compacta-recording"));
    f.setAttribute("/compacta", "format_version", kFormatVersion);
    f.setAttribute("/compacta", "records", 0L);

    f.createGroup("/parameters");
    writeLawAttributes(f, scene);
    f.setAttribute("/parameters", "n_particles", static_cast<long>(scene.spheres.size()));
    f.setAttribute("/parameters", "fields", params_.fields);
    const int die = DieWalls::find(scene).die;
    f.setAttribute("/parameters", "die_radius", die >= 0 ? std::get<Cylinder>(scene.walls[die].shape).radius : 0.0);
    auto scriptGives = [this](const std::string& k) { return params_.numbers.count(k) || params_.texts.count(k); };
    for (const auto& [k, v] : sceneNumbers_)
        if (!scriptGives(k)) f.setAttribute("/parameters", k, v);
    for (const auto& [k, v] : sceneTexts_)
        if (!scriptGives(k)) f.setAttribute("/parameters", k, v);
    for (const auto& [k, v] : params_.numbers) f.setAttribute("/parameters", k, v);
    for (const auto& [k, v] : params_.texts) f.setAttribute("/parameters", k, v);
    std::vector<std::string> names, kinds;
    for (const Wall& w : scene.walls) {
        names.push_back(w.name);
        kinds.push_back(std::holds_alternative<Plane>(w.shape) ? "plane" : "cylinder");
    }
    f.writeStrings("/parameters/wall_names", names);
    f.writeStrings("/parameters/wall_kinds", kinds);

    f.createGroup("/particles");
    f.createGroup("/particles/all");
    std::vector<double> radii;
    for (const Sphere& s : scene.spheres) radii.push_back(s.radius);
    f.writeDoubles("/particles/all/radius", radii, "m");
}

long Hdf5Recorder::checkAppendable(Hdf5File& f, const Scene& scene) const {
    // The header stays as the first run wrote it; the caller (py/compacta/resume.py) checks that it describes
    // this scene. What the recorder relies on is checked here.
    if (!f.exists("/compacta") || !f.exists("/parameters"))
        throw InputError("Hdf5Recorder: '" + params_.path +
                         "' is not a compacta recording, so it cannot be appended to");
    const long n = f.readLong("/parameters", "n_particles");
    if (n != static_cast<long>(scene.spheres.size()))
        throw InputError("Hdf5Recorder: '" + params_.path + "' records " + std::to_string(n) +
                         " particles, the scene has " + std::to_string(scene.spheres.size()));
    return f.readLong("/compacta", "records");
}

void Hdf5Recorder::open(const Scene& scene) {
    auto out = std::make_unique<Output>(params_.append ? Hdf5File::openForAppend(params_.path)
                                                       : Hdf5File::create(params_.path));
    Hdf5File& f = out->file;
    const long records = params_.append ? checkAppendable(f, scene) : 0;
    if (!params_.append) writeHeader(f, scene);
    out->particles = scene.spheres.size();
    if (wants("positions")) {
        f.createGroup("/particles/all/position");
        const hsize_t n = scene.spheres.size();
        out->positionStep = std::make_unique<Hdf5Series>(f, "/particles/all/position/step", Type::Int64,
                                                         std::vector<hsize_t>{}, "1", 256);
        out->positionValue = std::make_unique<Hdf5Series>(f, "/particles/all/position/value", Type::Float64,
                                                          std::vector<hsize_t>{n, 3}, "m", 1);
        if (scene.cell) {  // H5MD's box group: the cell changes with every compression step
            f.createGroup("/particles/all/box");
            f.setAttribute("/particles/all/box", "dimension", 3L);
            f.setAttribute("/particles/all/box", "boundary", std::vector<std::string>(3, "periodic"));
            f.createGroup("/particles/all/box/edges");
            out->boxStep = std::make_unique<Hdf5Series>(f, "/particles/all/box/edges/step", Type::Int64,
                                                        std::vector<hsize_t>{}, "1", 256);
            out->boxValue = std::make_unique<Hdf5Series>(f, "/particles/all/box/edges/value", Type::Float64,
                                                         std::vector<hsize_t>{3}, "m", 256);
        }
    }
    if (wants("punch") || wants("solver")) f.createGroup("/observables");
    if (wants("punch"))
        for (const auto& o : punchObservables()) {
            out->punchSteps.push_back(makeObservable(f, o, true));
            out->punchValues.push_back(makeObservable(f, o, false));
        }
    if (wants("solver"))
        for (const auto& o : solverObservables()) {
            out->solverSteps.push_back(makeObservable(f, o, true));
            out->solverValues.push_back(makeObservable(f, o, false));
        }
    if (wants("contacts") || wants("walls")) f.createGroup("/contacts");
    const auto* model = std::any_cast<ContactModel>(&scene.contactModel);
    const bool history = model && model->hasHistory();
    if (wants("contacts")) {
        f.createGroup("/contacts/pair");
        out->pairs = std::make_unique<ContactSeries>(f, "/contacts/pair", false, history);
    }
    if (wants("walls")) {
        f.createGroup("/contacts/wall");
        out->walls = std::make_unique<ContactSeries>(f, "/contacts/wall", true, history);
    }
    if (params_.append) checkRows(*out, records);
    // Every object exists: switch to SWMR, so that a reader opening the file while this process writes
    // (or after it was killed) sees a consistent state of the last flush, never a half-written record.
    f.startSwmrWrite();
    f.publish();
    out_ = std::move(out);
    records_ = records;
}

void Hdf5Recorder::checkRows(const Output& out, long records) const {
    // Every per-record series must end where the records do, or the next record would not line up with its
    // step; resume.py trims what a killed run left past its last complete record.
    std::vector<const Hdf5Series*> series;
    for (const auto* list : {&out.punchSteps, &out.punchValues, &out.solverSteps, &out.solverValues})
        for (const Hdf5Series& s : *list) series.push_back(&s);
    for (const auto* s : {out.positionStep.get(), out.positionValue.get(), out.boxStep.get(), out.boxValue.get()})
        if (s) series.push_back(s);
    for (const auto* c : {out.pairs.get(), out.walls.get()})
        if (c) series.insert(series.end(), {&c->step, &c->start, &c->count});
    for (const Hdf5Series* s : series)
        if (s->rows() != static_cast<hsize_t>(records))
            throw InputError("Hdf5Recorder: '" + params_.path + "' has " + std::to_string(s->rows()) + " rows in " +
                             s->path() + " but " + std::to_string(records) +
                             " complete records; continue a killed recording through compacta.resume");
}

void Hdf5Recorder::prepare(Scene& scene) {
    if (!out_) open(scene);
}

namespace {
void appendObservables(std::vector<Hdf5Series>& steps, std::vector<Hdf5Series>& values,
                       const std::vector<double>& v, long long step) {
    for (std::size_t k = 0; k < v.size(); ++k) {
        steps[k].append(&step, 1);
        values[k].append(&v[k], 1);
    }
}

template <class Contact, class Columns>
void appendContacts(ContactSeries& s, const std::vector<Contact>& contacts, long long step, Columns columns) {
    const long long start = static_cast<long long>(s.force.rows()), count = static_cast<long long>(contacts.size());
    std::vector<int> first(count), second(count);
    std::vector<double> delta(count), overlap(count), force(count), radius(count), normal(3 * count), maxOverlap(count);
    for (long long k = 0; k < count; ++k) {
        columns(contacts[k], first[k], second[k], delta[k], overlap[k], radius[k]);
        force[k] = contacts[k].force;
        maxOverlap[k] = contacts[k].maxOverlap;
        for (int d = 0; d < 3; ++d) normal[3 * k + d] = contacts[k].normal[d];
    }
    if (s.maxOverlap) s.maxOverlap->append(maxOverlap.data(), count);
    s.first.append(first.data(), count);
    s.second.append(second.data(), count);
    if (s.delta) s.delta->append(delta.data(), count);
    s.overlap.append(overlap.data(), count);
    s.force.append(force.data(), count);
    s.radius.append(radius.data(), count);
    s.normal.append(normal.data(), count);
    s.step.append(&step, 1);
    s.start.append(&start, 1);
    s.count.append(&count, 1);
}
}  // namespace

void Hdf5Recorder::run(Scene& scene) {
    if (!out_) open(scene);
    if (scene.spheres.size() != out_->particles)
        throw InputError("Hdf5Recorder: the number of particles changed during the recording");
    const long long step = scene.step();
    const bool needContacts = wants("contacts") || wants("walls") || wants("punch");
    if (needContacts) ensureContactsEvaluated(scene);

    if (out_->positionValue) {
        std::vector<double> xyz(3 * scene.spheres.size());
        for (std::size_t i = 0; i < scene.spheres.size(); ++i)
            for (int d = 0; d < 3; ++d) xyz[3 * i + d] = scene.spheres[i].position[d];
        out_->positionStep->append(&step, 1);
        out_->positionValue->append(xyz.data(), 1);
        if (out_->boxValue && scene.cell) {
            out_->boxStep->append(&step, 1);
            out_->boxValue->append(scene.cell->lengths.data(), 1);
        }
    }
    if (!out_->punchValues.empty())
        appendObservables(out_->punchSteps, out_->punchValues, punchValues(measureDie(scene)), step);
    if (!out_->solverValues.empty())
        appendObservables(out_->solverSteps, out_->solverValues, solverValues(scene.relaxation, scene.stepRetries), step);
    if (out_->pairs || out_->walls) {
        const ContactModel& model = contactModelOf(scene);
        const auto& spheres = scene.spheres;
        if (out_->pairs)
            appendContacts(*out_->pairs, scene.pairContacts, step,
                           [&](const PairContact& c, int& a, int& b, double&, double& overlap, double& radius) {
                               a = c.i;
                               b = c.j;
                               overlap = c.overlap;
                               radius = model.pairWithHistory(spheres[c.i].radius, spheres[c.j].radius, c.maxOverlap)
                                            .contactRadius(c.overlap);
                           });
        if (out_->walls)
            appendContacts(*out_->walls, scene.wallContacts, step,
                           [&](const WallContact& c, int& a, int& b, double& delta, double& overlap, double& radius) {
                               a = c.particle;
                               b = c.wall;
                               delta = c.delta;
                               overlap = 2.0 * c.delta;
                               radius = model.wallWithHistory(spheres[c.particle].radius, scene.walls[c.wall],
                                                              c.maxOverlap)
                                            .contactRadius(2.0 * c.delta);
                           });
    }
    // The record counts only once every part of it is on disk: flush it, then bump the counter and flush
    // again, so the counter never runs ahead of the data for a reader (or after a kill).
    out_->file.flush();
    ++records_;
    out_->file.updateAttribute("/compacta", "records", records_);
    out_->file.flush();
}

}  // namespace compacta
