#pragma once

namespace compacta {

// Decides on which steps an engine runs: always, or every n-th step starting at a phase.
class Trigger {
public:
    static Trigger always() { return Trigger(1, 0); }
    static Trigger every(long period, long phase = 0) { return Trigger(period, phase); }
    bool operator()(long step) const { return period_ > 0 && step >= phase_ && (step - phase_) % period_ == 0; }
    long period() const { return period_; }
    long phase() const { return phase_; }
private:
    Trigger(long period, long phase) : period_(period), phase_(phase) {}
    long period_;
    long phase_;
};

}  // namespace compacta
