#pragma once
#include "core/Engine.hpp"

#include <map>
#include <memory>
#include <string>
#include <vector>

namespace compacta {

class Hdf5File;
class Scene;

// Writes the requested fields of every step it runs on to an HDF5 file in the layout of
// doc/file-format.md, flushing after each record so a killed run keeps every completed step. The file is
// created, with zero records, before the scene's first pass (prepare), and is written in HDF5's SWMR mode,
// so concurrent readers and killed runs see only complete records. Fields:
// "positions", "contacts" (pair contacts), "walls" (wall contacts), "punch" (density, pressures, die
// reaction), "solver" (relaxation statistics). Only requested fields are computed or written. A law with
// history adds the column historyColumn ("max_overlap") to "contacts" and "walls".
class Hdf5Recorder final : public Engine {
public:
    struct Params {
        std::string path;                               // output file, truncated on the first record
        std::vector<std::string> fields = knownFields();  // every field by default
        std::map<std::string, double> numbers;          // extra /parameters attributes from the script
        std::map<std::string, std::string> texts;
        // Append to the existing recording at path (cleanly closed, each per-record dataset exactly
        // /compacta@records rows long, as compacta.resume prepares it) instead of creating one: the header
        // (parameters, radii) stays as it is and the records continue.
        bool append = false;
    };
    static const std::vector<std::string>& knownFields();
    // The contact column of a law with history: each contact's largest overlap, this step included [m].
    static constexpr const char* historyColumn = "max_overlap";

    explicit Hdf5Recorder(Params p, std::string label = "", Trigger when = Trigger::always());
    ~Hdf5Recorder() override;
    void prepare(Scene& scene) override;
    void run(Scene& scene) override;
    const char* typeName() const override { return "Hdf5Recorder"; }
    long records() const { return records_; }
    const Params& params() const { return params_; }
    // Closes the file; a later run starts a new file.
    void close();
    // The /parameters attributes that describe the scene's engines and bed (py/compacta/settings.py sets them
    // whenever a scene's engine list changes), written before the script's own numbers and texts, which win
    // where a name is in both. Without effect on a file already open, whose header is written.
    void setSceneParameters(std::map<std::string, double> numbers, std::map<std::string, std::string> texts) {
        sceneNumbers_ = std::move(numbers);
        sceneTexts_ = std::move(texts);
    }

private:
    struct Output;
    bool wants(const std::string& field) const;
    void open(const Scene& scene);
    void writeHeader(Hdf5File& f, const Scene& scene) const;
    // The number of complete records of a file to append to, after checking it is one for this scene.
    long checkAppendable(Hdf5File& f, const Scene& scene) const;
    void checkRows(const Output& out, long records) const;

    Params params_;
    std::map<std::string, double> sceneNumbers_;
    std::map<std::string, std::string> sceneTexts_;
    std::unique_ptr<Output> out_;
    long records_ = 0;
};

}  // namespace compacta
