// Bulk Verilator harness for the `specular` unit (cubispec).
//
// Streams every vector of a stimulus file through the Verilated model with
// optional random input gaps and random output back-pressure, compares every
// output with the golden model's expected code in order, checks the
// valid/ready protocol, and prints a one-line JSON summary on stdout.
// Exit status: 0 all vectors matched and the protocol held, 1 a mismatch or a
// protocol error, 2 a usage or file error.
//
// Compile-time parameters (passed by cubispec.sim.verilator with -CFLAGS):
//   HARNESS_N_MATERIALS  materials in the ROM; the unit has i_material only if > 1
//   HARNESS_X_WIDTH      width of i_x
//   HARNESS_Y_WIDTH      width of o_y
//   HARNESS_TRACE        1 when built with --trace (enables --vcd FILE)
//   HARNESS_USER_WIDTH   width of i_user/o_user (0: the unit has none); vector
//                        i carries user_tag(i), checked on its output
//
// Stimulus file (little-endian), one of two layouts:
//   char[8]  "CUBISIM1"        every vector's inputs given
//   uint64   count
//   uint64   reserved (0)
//   uint64   x[count]          input codes
//   uint64   expected[count]   expected output codes
//   uint32   material[count]   ROM indices
// or
//   char[8]  "CUBISIM2"        an exhaustive range: vector i is material
//   uint64   count             i % HARNESS_N_MATERIALS at input code
//   uint64   first             first + i / HARNESS_N_MATERIALS
//   uint64   expected[count]
//
// Options (see usage()): --seed N, --ready-prob P (o_ready high with
// probability P each cycle), --valid-prob P (i_valid likewise), --latency L
// (a vector delivered sooner than L cycles after it was accepted is an
// error), --reset-at C[,C...] and --reset-cycles K (rst high for K cycles at
// those cycles; the vectors in flight are lost and sent again, so every
// vector is still checked), --repeat R (stream the file R times), --progress N
// ("progress done total" on stderr every N vectors), --stall-limit S, --vcd FILE,
// --outputs FILE (the code delivered for each vector, in the file's order),
// --shuffle N (stream the vectors in a random order seeded by N; positions,
// outputs and reports keep the file's order).
//
// --serve (the only argument): run job after job, one per line of stdin,
// each line the options above separated by tabs; every line a job prints
// (reports, progress, its summary last) goes to stdout, and the process
// ends at the end of stdin. Memory freed by a job stays in the process for
// the next one, so that a job's buffers are not faulted in afresh.
//
// Checks, besides every output code: no output while no vector is in flight
// (nothing from before a reset comes out after it), o_valid low in the first
// cycle after a reset, o_valid, o_y (and o_user) held while o_ready is low,
// the minimum latency, no stall, and each output's o_user equal to the
// i_user of its own input.
//
// Cycle model: inputs change while clk is low; one evaluation settles them,
// the handshakes are sampled, then clk rises and one evaluation clocks the
// design. A vector's latency is the number of cycles from the cycle in which
// it was accepted (i_valid & i_ready) to the cycle in which it was delivered
// (o_valid & o_ready). The simulation loop alone is timed ("seconds").

#include <malloc.h>

#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "Vspecular.h"
#include "verilated.h"
#if HARNESS_TRACE
#include "verilated_vcd_c.h"
#endif

#ifndef HARNESS_N_MATERIALS
#error "HARNESS_N_MATERIALS must be defined"
#endif
#ifndef HARNESS_X_WIDTH
#error "HARNESS_X_WIDTH must be defined"
#endif
#ifndef HARNESS_Y_WIDTH
#error "HARNESS_Y_WIDTH must be defined"
#endif
#ifndef HARNESS_TRACE
#define HARNESS_TRACE 0
#endif
#ifndef HARNESS_USER_WIDTH
#define HARNESS_USER_WIDTH 0
#endif

// The hot loop calls the model's root evaluation directly instead of eval():
// eval() also sweeps a garbage list and flushes a message queue under mutexes
// on every call, which this design (no dynamic objects, no $display) never
// uses, and which costs more than evaluating the unit itself. The first
// evaluation always goes through eval() so that initialisation runs. A
// tracing build keeps eval() (it marks trace activity there).
#ifndef HARNESS_DIRECT_EVAL
#define HARNESS_DIRECT_EVAL (!HARNESS_TRACE)
#endif
//
// The rising edge (HARNESS_EVAL_EDGE) skips the input-combinational region
// too: the falling-edge evaluation just before it settled the same inputs
// (only clk changes between them, and no logic reads clk but the clocked
// processes), so that region would recompute what it holds; it was a
// quarter of the model's time. Only the active and NBA regions run: the
// edge's triggers, the clocked processes and what depends on them.
#if HARNESS_DIRECT_EVAL
#include "Vspecular___024root.h"
void Vspecular___024root___eval(Vspecular___024root* vlSelf);
bool Vspecular___024root___eval_phase__act(Vspecular___024root* vlSelf);
bool Vspecular___024root___eval_phase__nba(Vspecular___024root* vlSelf);
static inline void harness_eval_edge(Vspecular___024root* root) {
    uint32_t rounds = 0;
    do {
        if (VL_UNLIKELY(++rounds > 10000)) {
            std::fprintf(stderr, "harness: the NBA region did not converge\n");
            std::exit(2);
        }
        root->__VactIterCount = 0;
        do {
            ++root->__VactIterCount;
            root->__VactPhaseResult = Vspecular___024root___eval_phase__act(root);
        } while (root->__VactPhaseResult);
        root->__VnbaPhaseResult = Vspecular___024root___eval_phase__nba(root);
    } while (root->__VnbaPhaseResult);
}
#define HARNESS_EVAL() Vspecular___024root___eval(root)
#define HARNESS_EVAL_EDGE() harness_eval_edge(root)
#else
#define HARNESS_EVAL() top->eval()
#define HARNESS_EVAL_EDGE() top->eval()
#endif

static_assert(HARNESS_X_WIDTH >= 1 && HARNESS_X_WIDTH <= 64, "i_x must be 1..64 bits");
static_assert(HARNESS_Y_WIDTH >= 1 && HARNESS_Y_WIDTH <= 64, "o_y must be 1..64 bits");
static_assert(HARNESS_USER_WIDTH >= 0 && HARNESS_USER_WIDTH <= 64, "i_user must be 0..64 bits");

namespace {

// Where a job's reports go: stderr, or stdout under --serve (its lines then
// come before the job's summary, on one stream).
FILE* report = stderr;

constexpr uint64_t width_mask(int w) { return w >= 64 ? ~uint64_t(0) : ((uint64_t(1) << w) - 1); }
constexpr uint64_t X_MASK = width_mask(HARNESS_X_WIDTH);
constexpr uint64_t Y_MASK = width_mask(HARNESS_Y_WIDTH);
constexpr uint64_t U_MASK = HARNESS_USER_WIDTH ? width_mask(HARNESS_USER_WIDTH) : 0;

// The user bits vector i carries: splitmix64 of i (cubispec.sim.stream.user_tag).
inline uint64_t user_tag(uint64_t i) {
    uint64_t z = i * 0x9e3779b97f4a7c15ull + 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return (z ^ (z >> 31)) & U_MASK;
}

// In-flight vectors are tracked in a ring of accept cycles; more than this
// many accepted but undelivered vectors is a protocol error.
constexpr uint64_t RING = 1u << 16;
constexpr uint64_t RING_MASK = RING - 1;

// xoshiro256** seeded by splitmix64: fast, good enough for stimulus choices.
struct Rng {
    uint64_t s[4];
    explicit Rng(uint64_t seed) {
        for (auto& w : s) {
            seed += 0x9e3779b97f4a7c15ull;
            uint64_t z = seed;
            z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
            z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
            w = z ^ (z >> 31);
        }
    }
    static inline uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
    inline uint64_t next() {
        const uint64_t result = rotl(s[1] * 5, 7) * 9;
        const uint64_t t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = rotl(s[3], 45);
        return result;
    }
};

struct Options {
    std::string stim;
    std::string vcd;
    std::string outputs;
    uint64_t seed = 1;
    double ready_prob = 1.0;
    double valid_prob = 1.0;
    uint64_t min_latency = 0;
    std::vector<uint64_t> reset_at;
    uint64_t reset_cycles = 2;
    bool shuffle = false;
    uint64_t shuffle_seed = 0;
    uint64_t repeat = 1;
    uint64_t progress = 0;
    uint64_t stall_limit = 1000000;
    uint64_t max_report = 10;
};

[[noreturn]] void usage(const char* msg) {
    std::fprintf(stderr,
                 "harness: %s\n"
                 "usage: harness --stim FILE [--seed N] [--ready-prob P] [--valid-prob P]\n"
                 "               [--latency L] [--reset-at C[,C...]] [--reset-cycles K]\n"
                 "               [--repeat R] [--progress N] [--stall-limit S]\n"
                 "               [--max-report K] [--vcd FILE] [--outputs FILE] [--shuffle N]\n"
                 "       harness --serve   (jobs of those options, tab-separated, one per line of stdin)\n",
                 msg);
    std::exit(2);
}

uint64_t parse_u64(const char* opt, const char* s) {
    char* end = nullptr;
    errno = 0;
    unsigned long long v = std::strtoull(s, &end, 0);
    if (errno || !end || *end || *s == '-') {
        std::string m = std::string(opt) + " expects an unsigned integer, not '" + s + "'";
        usage(m.c_str());
    }
    return v;
}

double parse_prob(const char* opt, const char* s) {
    char* end = nullptr;
    double v = std::strtod(s, &end);
    if (!end || *end || !(v >= 0.0 && v <= 1.0)) {
        std::string m = std::string(opt) + " expects a probability in [0, 1], not '" + s + "'";
        usage(m.c_str());
    }
    return v;
}

Options parse(int argc, char** argv) {
    Options o;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (a.rfind("+verilator", 0) == 0) continue;  // Verilator's own plusargs
        if (i + 1 >= argc) usage(("missing value after " + a).c_str());
        const char* v = argv[++i];
        if (a == "--stim") o.stim = v;
        else if (a == "--vcd") o.vcd = v;
        else if (a == "--outputs") o.outputs = v;
        else if (a == "--shuffle") {
            o.shuffle = true;
            o.shuffle_seed = parse_u64("--shuffle", v);
        }
        else if (a == "--seed") o.seed = parse_u64("--seed", v);
        else if (a == "--ready-prob") o.ready_prob = parse_prob("--ready-prob", v);
        else if (a == "--valid-prob") o.valid_prob = parse_prob("--valid-prob", v);
        else if (a == "--latency") o.min_latency = parse_u64("--latency", v);
        else if (a == "--reset-cycles") o.reset_cycles = parse_u64("--reset-cycles", v);
        else if (a == "--repeat") o.repeat = parse_u64("--repeat", v);
        else if (a == "--progress") o.progress = parse_u64("--progress", v);
        else if (a == "--stall-limit") o.stall_limit = parse_u64("--stall-limit", v);
        else if (a == "--max-report") o.max_report = parse_u64("--max-report", v);
        else if (a == "--reset-at") {
            std::string list = v;
            size_t start = 0;
            while (start <= list.size()) {
                size_t comma = list.find(',', start);
                std::string item = list.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
                if (!item.empty()) o.reset_at.push_back(parse_u64("--reset-at", item.c_str()));
                if (comma == std::string::npos) break;
                start = comma + 1;
            }
        } else usage(("unknown option " + a).c_str());
    }
    if (o.stim.empty()) usage("--stim FILE is required");
    if (o.repeat < 1) usage("--repeat must be >= 1");
    if (o.reset_cycles < 1) usage("--reset-cycles must be >= 1");
#if !HARNESS_TRACE
    if (!o.vcd.empty()) usage("--vcd needs a harness built with tracing (build_harness(trace=True))");
#endif
    for (size_t i = 1; i < o.reset_at.size(); ++i)
        if (o.reset_at[i] <= o.reset_at[i - 1]) usage("--reset-at cycles must be increasing");
    return o;
}

// A job's vectors in the order they are streamed. A given (CUBISIM1) file's
// inputs are held; a range's (CUBISIM2) follow from each vector's position
// in the file, so that a job holds only its expected codes, its order and
// its outputs (24 bytes a vector: on some virtual machines a page faulted
// in afresh costs more than the vectors it holds take to simulate).
struct Stimulus {
    uint64_t count = 0;
    bool range = false;
    uint64_t first = 0;                  // a range's first input code
    std::vector<uint64_t> x, expected;   // x (and material): a given file's only
    std::vector<uint32_t> material;
    std::vector<uint64_t> order;         // the file position of each streamed vector (empty: the file's order)

    uint64_t position(uint64_t i) const { return order.empty() ? i : order[i]; }
    uint64_t x_at(uint64_t i) const { return range ? first + position(i) / HARNESS_N_MATERIALS : x[i]; }
    uint32_t material_at(uint64_t i) const {
        return range ? uint32_t(position(i) % HARNESS_N_MATERIALS) : material[i];
    }
};

Stimulus load(const std::string& path) {
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) {
        std::fprintf(stderr, "harness: cannot open stimulus file %s: %s\n", path.c_str(), std::strerror(errno));
        std::exit(2);
    }
    char magic[8];
    uint64_t head[2];
    Stimulus s;
    bool ok = std::fread(magic, 1, 8, f) == 8 && std::fread(head, sizeof(uint64_t), 2, f) == 2;
    const bool given = ok && std::memcmp(magic, "CUBISIM1", 8) == 0;
    const bool range = ok && std::memcmp(magic, "CUBISIM2", 8) == 0;
    ok = given || range;
    if (ok) {
        s.count = head[0];
        s.range = range;
        s.expected.resize(s.count);
        if (given) {
            s.x.resize(s.count);
            s.material.resize(s.count);
            ok = std::fread(s.x.data(), sizeof(uint64_t), s.count, f) == s.count
                 && std::fread(s.expected.data(), sizeof(uint64_t), s.count, f) == s.count
                 && std::fread(s.material.data(), sizeof(uint32_t), s.count, f) == s.count;
        } else {
            s.first = head[1];
            ok = std::fread(s.expected.data(), sizeof(uint64_t), s.count, f) == s.count;
        }
    }
    std::fclose(f);
    if (!ok) {
        std::fprintf(stderr, "harness: %s is not a complete CUBISIM1 or CUBISIM2 stimulus file\n", path.c_str());
        std::exit(2);
    }
    if (s.count == 0) {
        std::fprintf(stderr, "harness: %s holds no vectors\n", path.c_str());
        std::exit(2);
    }
    if (s.range && ((s.first & ~X_MASK) || ((s.first + (s.count - 1) / HARNESS_N_MATERIALS) & ~X_MASK))) {
        std::fprintf(stderr, "harness: the range from x code %" PRIu64 " (%" PRIu64 " vectors) does not fit %d bits\n",
                     s.first, s.count, HARNESS_X_WIDTH);
        std::exit(2);
    }
    for (uint64_t i = 0; i < (s.range ? 0 : s.count); ++i) {
        if (s.x[i] & ~X_MASK) {
            std::fprintf(stderr, "harness: vector %" PRIu64 ": x code %" PRIu64 " does not fit %d bits\n", i, s.x[i],
                         HARNESS_X_WIDTH);
            std::exit(2);
        }
        if (s.material[i] >= (uint32_t)HARNESS_N_MATERIALS) {
            std::fprintf(stderr, "harness: vector %" PRIu64 ": material %u outside 0..%d\n", i, s.material[i],
                         HARNESS_N_MATERIALS - 1);
            std::exit(2);
        }
    }
    return s;
}

uint64_t threshold(double p) {
    // Event happens when a 32-bit random draw is below the threshold; p = 1 always.
    if (p >= 1.0) return uint64_t(1) << 32;
    return (uint64_t)(p * 4294967296.0);
}

}  // namespace

int run(int argc, char** argv) {
    Options opt = parse(argc, argv);
    Stimulus st = load(opt.stim);
    // --shuffle: stream the file's vectors in a random order (a seeded
    // Fisher-Yates permutation); positions, outputs and reports stay the
    // file's own.
    if (opt.shuffle) {
        // The swaps done on the positions are done on the held arrays too,
        // so that each holds its streamed order with no second copy.
        st.order.resize(st.count);
        for (uint64_t i = 0; i < st.count; ++i) st.order[i] = i;
        Rng order(opt.shuffle_seed ^ 0x5bd1e9955bd1e995ull);
        for (uint64_t i = st.count - 1; i > 0; --i) {
            // Lemire's multiply-shift: an index in 0 .. i, as good as the draw's top bits.
            const uint64_t j = (uint64_t)(((unsigned __int128)order.next() * (i + 1)) >> 64);
            std::swap(st.order[i], st.order[j]);
            std::swap(st.expected[i], st.expected[j]);
            if (!st.range) {
                std::swap(st.x[i], st.x[j]);
                std::swap(st.material[i], st.material[j]);
            }
        }
    }

    auto ctx = std::make_unique<VerilatedContext>();
    ctx->commandArgs(argc, argv);
    auto top = std::make_unique<Vspecular>(ctx.get(), "specular");
#if HARNESS_DIRECT_EVAL
    Vspecular___024root* const root = top->rootp;
#endif
#if HARNESS_TRACE
    std::unique_ptr<VerilatedVcdC> tfp;
    if (!opt.vcd.empty()) {
        ctx->traceEverOn(true);
        tfp = std::make_unique<VerilatedVcdC>();
        top->trace(tfp.get(), 99);
        tfp->open(opt.vcd.c_str());
    }
    uint64_t vcd_time = 0;
#define HARNESS_DUMP()                      \
    do {                                    \
        if (tfp) tfp->dump(vcd_time);       \
        ++vcd_time;                         \
    } while (0)
#else
#define HARNESS_DUMP() \
    do {               \
    } while (0)
#endif

    Rng rng(opt.seed);
    const uint64_t ready_thr = threshold(opt.ready_prob);
    const uint64_t valid_thr = threshold(opt.valid_prob);
    const uint64_t total = st.count * opt.repeat;
    const uint64_t* ex = st.expected.data();
    std::vector<uint64_t> accept(RING);
    // What the unit delivered for each vector (the last repeat's), in the
    // streamed order, for measuring its accuracy on its own outputs
    // (--outputs); written in order here, put in the file's after the loop
    // (a store to a random place per vector slowed the loop by half).
    const bool record = !opt.outputs.empty();
    std::vector<uint64_t> got(record ? st.count : 0, 0);

    // Counters. *_idx count vectors over all repeats; *_pos index the file.
    uint64_t in_idx = 0, out_idx = 0, in_pos = 0, out_pos = 0;
    uint64_t cycle = 0, mismatches = 0, protocol_errors = 0, reported = 0, resets = 0;
    uint64_t min_lat = UINT64_MAX, max_lat = 0, last_progress = 0, next_report = opt.progress;
    uint64_t lost_in_reset = 0;
    bool have_first = false;
    uint64_t f_index = 0, f_pos = 0, f_mat = 0, f_x = 0, f_exp = 0, f_got = 0, f_cycle = 0;
    std::string first_protocol;
    size_t reset_k = 0;
    uint64_t reset_left = 0;

    // Output stability under back-pressure: valid and data must hold while not taken.
    bool held = false, just_reset = true;  // the power-on reset came first
    uint64_t held_y = 0, held_u = 0;

    auto protocol = [&](const std::string& what) {
        if (protocol_errors == 0) first_protocol = what + " (cycle " + std::to_string(cycle) + ")";
        if (protocol_errors < opt.max_report)
            std::fprintf(report, "PROTOCOL cycle %" PRIu64 ": %s\n", cycle, what.c_str());
        ++protocol_errors;
    };

    // Power-on: reset for reset_cycles cycles with both sides idle.
    top->clk = 0;
    top->rst = 1;
    top->i_valid = 0;
    top->i_x = 0;
#if HARNESS_N_MATERIALS > 1
    top->i_material = 0;
#endif
#if HARNESS_USER_WIDTH
    top->i_user = 0;
#endif
    top->o_ready = 0;
    top->eval();
    HARNESS_DUMP();
    for (uint64_t k = 0; k < opt.reset_cycles; ++k) {
        top->clk = 1;
        HARNESS_EVAL();
        HARNESS_DUMP();
        top->clk = 0;
        HARNESS_EVAL();
        HARNESS_DUMP();
    }

    // Records a mismatch (cold path).
    auto mismatch = [&](uint64_t y, uint64_t e) {
        if (!have_first) {
            have_first = true;
            f_index = out_idx;
            f_pos = st.position(out_pos);
            f_mat = st.material_at(out_pos);
            f_x = st.x_at(out_pos);
            f_exp = e;
            f_got = y;
            f_cycle = cycle;
        }
        if (reported < opt.max_report) {
            std::fprintf(report,
                         "MISMATCH vector %" PRIu64 " (cycle %" PRIu64 "): material %u x %" PRIu64 " (0x%" PRIx64
                         ") expected %" PRIu64 " (0x%" PRIx64 ") got %" PRIu64 " (0x%" PRIx64 ")\n",
                         out_idx, cycle, st.material_at(out_pos), st.x_at(out_pos), st.x_at(out_pos), e, e, y, y);
            ++reported;
        }
        ++mismatches;
    };
    if (opt.progress == 0) next_report = UINT64_MAX;
    const uint64_t count = st.count;

    // The hot loop. The common case (a random handshake, matching outputs)
    // runs without data-dependent branches; anything unusual (a reset, a
    // mismatch, a protocol error, a progress line) takes one cold branch.
    auto t0 = std::chrono::steady_clock::now();
    while (out_idx < total) {
        const uint64_t r = rng.next();
        if (VL_UNLIKELY(reset_left == 0 && reset_k < opt.reset_at.size() && cycle >= opt.reset_at[reset_k])) {
            reset_left = opt.reset_cycles;
            ++resets;
            // Resets scheduled inside this one merge with it.
            while (reset_k < opt.reset_at.size() && opt.reset_at[reset_k] < cycle + opt.reset_cycles) ++reset_k;
        }
        const bool in_reset = reset_left != 0;
        const bool v = !in_reset & (in_idx < total) & ((r & 0xffffffffull) < valid_thr);
        const bool rd = (r >> 32) < ready_thr;

        top->clk = 0;
        top->rst = in_reset;
        top->i_valid = v;
        top->i_x = st.x_at(in_pos);
#if HARNESS_N_MATERIALS > 1
        top->i_material = st.material_at(in_pos);
#endif
#if HARNESS_USER_WIDTH
        top->i_user = user_tag(in_idx);
        const uint64_t u = (uint64_t)top->o_user & U_MASK;
#else
        const uint64_t u = 0;
#endif
        top->o_ready = rd;
        HARNESS_EVAL();
        HARNESS_DUMP();

        const bool ov = top->o_valid;
        const bool ir = top->i_ready;
        const uint64_t y = (uint64_t)top->o_y & Y_MASK;
        const bool take = ov & rd;
        const bool in_flight = out_idx < in_idx;
        const uint64_t e = ex[out_pos];
        const uint64_t lat = cycle - accept[out_idx & RING_MASK];
        const bool unusual = in_reset | just_reset | (held & (!ov | (y != held_y) | (u != held_u)))
                             | (take & (!in_flight | (y != e) | (lat < opt.min_latency) | (u != user_tag(out_idx))))
                             | (out_idx + take >= next_report) | (in_idx - out_idx >= RING);
        if (VL_UNLIKELY(unusual)) {
            if (in_reset) {
                held = false;
                if (--reset_left == 0) {
                    // Everything in flight is lost; send it again after the reset.
                    lost_in_reset += in_idx - out_idx;
                    in_idx = out_idx;
                    in_pos = out_pos;
                    just_reset = true;
                }
                last_progress = cycle;
                goto clock;
            }
            if (just_reset) {
                just_reset = false;
                if (ov) protocol("o_valid high in the first cycle after reset");
            }
            if (held && (!ov || y != held_y || u != held_u))
                protocol("o_valid/o_y/o_user changed while o_ready was low");
            if (take && !in_flight) protocol("o_valid high with no vector in flight");
            if (take && in_flight) {
                if (lat < opt.min_latency)
                    protocol("vector " + std::to_string(out_idx) + " delivered after " + std::to_string(lat) +
                             " cycles, below the latency " + std::to_string(opt.min_latency));
                if (y != e) mismatch(y, e);
                if (u != user_tag(out_idx))
                    protocol("vector " + std::to_string(out_idx) + " came out with user bits " + std::to_string(u) +
                             ", its input carried " + std::to_string(user_tag(out_idx)));
            }
            if (out_idx + (take & in_flight) >= next_report) {
                std::fprintf(report, "progress %" PRIu64 " %" PRIu64 "\n", out_idx + 1, total);
                std::fflush(report);
                next_report += opt.progress;
            }
            if (in_idx - out_idx >= RING) {
                protocol(std::to_string(RING) + " vectors accepted and not delivered");
                break;
            }
        }
        {
            // Deliver and accept, branch-free.
            const bool deliver = take & in_flight;
            const bool accepted = v & ir;
            if (record & deliver) got[out_pos] = y;  // record is fixed for the run: always predicted
            min_lat = std::min(min_lat, deliver ? lat : UINT64_MAX);
            max_lat = std::max(max_lat, deliver ? lat : uint64_t(0));
            out_idx += deliver;
            out_pos += deliver;
            out_pos = out_pos == count ? 0 : out_pos;
            accept[in_idx & RING_MASK] = accepted ? cycle : accept[in_idx & RING_MASK];
            in_idx += accepted;
            in_pos += accepted;
            in_pos = in_pos == count ? 0 : in_pos;
            last_progress = (deliver | accepted) ? cycle : last_progress;
            held = ov & !rd;
            held_y = y;
            held_u = u;
        }
    clock:
        top->clk = 1;
        HARNESS_EVAL_EDGE();
        HARNESS_DUMP();
        ++cycle;
        if (VL_UNLIKELY(cycle - last_progress > opt.stall_limit)) {
            protocol("no handshake for " + std::to_string(opt.stall_limit) + " cycles (stalled)");
            break;
        }
    }
    auto t1 = std::chrono::steady_clock::now();
    top->final();
#if HARNESS_TRACE
    if (tfp) tfp->close();
#endif

    if (record && !st.order.empty()) {
        // Back to the file's order, in the expected codes' buffer: they are done with.
        for (uint64_t i = 0; i < got.size(); ++i) st.expected[st.order[i]] = got[i];
        got.swap(st.expected);
    }
    if (record) {
        // In place when the file is there (a served job's, reused): its pages stay.
        std::FILE* f = std::fopen(opt.outputs.c_str(), "r+b");
        if (!f) f = std::fopen(opt.outputs.c_str(), "wb");
        if (!f || std::fwrite(got.data(), sizeof(uint64_t), got.size(), f) != got.size() || std::fclose(f) != 0) {
            std::fprintf(stderr, "harness: cannot write %s: %s\n", opt.outputs.c_str(), std::strerror(errno));
            return 2;
        }
    }
    const double secs = std::chrono::duration<double>(t1 - t0).count();
    const bool ok = mismatches == 0 && protocol_errors == 0 && out_idx == total;
    if (out_idx != total && protocol_errors == 0) first_protocol = "run ended before every vector was delivered";

    if (have_first)
        std::fprintf(report,
                     "FAIL: %" PRIu64 " of %" PRIu64 " vectors mismatched; first: vector %" PRIu64 " material %" PRIu64
                     " x %" PRIu64 " expected %" PRIu64 " got %" PRIu64 "\n",
                     mismatches, out_idx, f_index, f_mat, f_x, f_exp, f_got);
    else if (!ok)
        std::fprintf(report, "FAIL: %s\n", first_protocol.c_str());
    std::fflush(report);

    std::printf("{\"ok\": %s, \"vectors\": %" PRIu64 ", \"total\": %" PRIu64 ", \"mismatches\": %" PRIu64
                ", \"cycles\": %" PRIu64 ", \"seconds\": %.9f, \"vectors_per_second\": %.1f",
                ok ? "true" : "false", out_idx, total, mismatches, cycle, secs, secs > 0 ? out_idx / secs : 0.0);
    if (min_lat == UINT64_MAX) std::printf(", \"min_latency\": null, \"max_latency\": null");
    else std::printf(", \"min_latency\": %" PRIu64 ", \"max_latency\": %" PRIu64, min_lat, max_lat);
    std::printf(", \"resets\": %" PRIu64 ", \"resent_after_reset\": %" PRIu64 ", \"protocol_errors\": %" PRIu64,
                resets, lost_in_reset, protocol_errors);
    if (first_protocol.empty()) std::printf(", \"protocol_error\": null");
    else {
        std::printf(", \"protocol_error\": \"");
        for (char c : first_protocol) {
            if (c == '"' || c == '\\') std::putchar('\\');
            std::putchar(c);
        }
        std::printf("\"");
    }
    if (have_first)
        std::printf(", \"first_mismatch\": {\"index\": %" PRIu64 ", \"position\": %" PRIu64 ", \"material\": %" PRIu64
                    ", \"x\": %" PRIu64 ", \"expected\": %" PRIu64 ", \"got\": %" PRIu64 ", \"cycle\": %" PRIu64 "}",
                    f_index, f_pos, f_mat, f_x, f_exp, f_got, f_cycle);
    else std::printf(", \"first_mismatch\": null");
    std::printf("}\n");
    std::fflush(stdout);
    return ok ? 0 : 1;
}

int main(int argc, char** argv) {
    // Freed memory stays in the process (no mmap'd chunks, no trimming): a
    // page faulted in afresh costs more than the vector it holds on some
    // virtual machines, and a served job reuses the last one's pages.
    mallopt(M_MMAP_MAX, 0);
    mallopt(M_TRIM_THRESHOLD, INT32_MAX);
    if (argc != 2 || std::strcmp(argv[1], "--serve") != 0) return run(argc, argv);
    report = stdout;
    std::string line;
    while (std::getline(std::cin, line)) {
        std::vector<std::string> args{argv[0]};
        size_t start = 0;
        while (start <= line.size()) {
            const size_t tab = line.find('\t', start);
            args.push_back(line.substr(start, tab == std::string::npos ? std::string::npos : tab - start));
            if (tab == std::string::npos) break;
            start = tab + 1;
        }
        std::vector<char*> av;
        for (auto& a : args) av.push_back(a.data());
        av.push_back(nullptr);
        run(int(args.size()), av.data());
    }
    return 0;
}
