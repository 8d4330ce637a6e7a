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
// Loaded (the same source linked as a shared library): cubispec_harness_job()
// runs one job in the caller's process, its stimulus an exhaustive range
// whose expected codes are the caller's memory, its outputs written to the
// caller's memory, its reports and summary returned as text; a job's error
// (a bad option, a model that calls $fatal or does not converge) is its
// status 2 and a line of text, never the end of the process. Its options are
// those above, separated by tabs, without --stim, --outputs and --vcd.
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
// (o_valid & o_ready). The simulation loop alone is timed: "seconds" of
// wall time, "cpu_seconds" of its thread's CPU time (what it cost a core,
// whatever else the machine ran meanwhile).

#include <malloc.h>
#include <sys/mman.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cinttypes>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <memory>
#include <stdexcept>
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
[[noreturn]] static void fail(const std::string& what);
static inline void harness_eval_edge(Vspecular___024root* root) {
    uint32_t rounds = 0;
    do {
        if (VL_UNLIKELY(++rounds > 10000)) fail("the NBA region did not converge");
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

// A job that cannot run: a bad option or file, or a model that stops. Thrown,
// so that a loaded job returns its status instead of ending the caller's process.
struct Failure : std::runtime_error {
    bool usage;
    Failure(const std::string& what, bool usage_) : std::runtime_error(what), usage(usage_) {}
};

[[noreturn]] static void fail(const std::string& what) { throw Failure(what, false); }

// The model's $stop, $fatal and fatal errors (Verilator's default prints
// and exits): this job's failure. Built with -DVL_USER_FATAL.
void vl_fatal(const char* filename, int linenum, const char* hier, const char* msg) {
    (void)hier;
    const char* slash = std::strrchr(filename, '/');  // the build's folder says nothing
    fail(std::string("the model stopped: ") + (slash ? slash + 1 : filename) + ":" + std::to_string(linenum) + ": " +
         msg);
}

namespace {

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

// A job's array of n Ts, uninitialised, in transparent huge pages where the
// system gives them on request (madvise; "madvise" is a common default). On
// some virtual machines a 4 kB page faulted in afresh costs 2-10 us, more
// than the vectors it holds take to simulate; a 2 MB page costs about as
// much as sixteen. A loaded job's process was started by someone else, so
// the harness asks for its own big buffers rather than through glibc's
// tunables; freed, they stay in the process for the next job.
template <class T>
class Buffer {
  public:
    Buffer() = default;
    explicit Buffer(uint64_t n) : n_(n) {
        constexpr size_t HUGE_PAGE = size_t(2) << 20;
        const size_t bytes = std::max<size_t>(sizeof(T), n * sizeof(T));
        if (bytes >= HUGE_PAGE) {
            const size_t whole = (bytes + HUGE_PAGE - 1) / HUGE_PAGE * HUGE_PAGE;
            p_ = static_cast<T*>(std::aligned_alloc(HUGE_PAGE, whole));
            if (p_) madvise(p_, whole, MADV_HUGEPAGE);  // advice: refused, the pages are plain ones
        } else p_ = static_cast<T*>(std::malloc(bytes));
        if (!p_) throw std::bad_alloc();
    }
    Buffer(Buffer&& o) noexcept : p_(o.p_), n_(o.n_) { o.p_ = nullptr, o.n_ = 0; }
    Buffer& operator=(Buffer&& o) noexcept {
        std::swap(p_, o.p_);
        std::swap(n_, o.n_);
        return *this;
    }
    Buffer(const Buffer&) = delete;
    Buffer& operator=(const Buffer&) = delete;
    ~Buffer() { std::free(p_); }
    T& operator[](uint64_t i) { return p_[i]; }
    const T& operator[](uint64_t i) const { return p_[i]; }
    T* data() { return p_; }
    uint64_t size() const { return n_; }
    bool empty() const { return n_ == 0; }

  private:
    T* p_ = nullptr;
    uint64_t n_ = 0;
};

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

constexpr const char* USAGE =
    "usage: harness --stim FILE [--seed N] [--ready-prob P] [--valid-prob P]\n"
    "               [--latency L] [--reset-at C[,C...]] [--reset-cycles K]\n"
    "               [--repeat R] [--progress N] [--stall-limit S]\n"
    "               [--max-report K] [--vcd FILE] [--outputs FILE] [--shuffle N]\n";

[[noreturn]] void usage(const std::string& msg) { throw Failure(msg, true); }

uint64_t parse_u64(const char* opt, const char* s) {
    char* end = nullptr;
    errno = 0;
    unsigned long long v = std::strtoull(s, &end, 0);
    if (errno || !end || *end || *s == '-') {
        std::string m = std::string(opt) + " expects an unsigned integer, not '" + s + "'";
        usage(m);
    }
    return v;
}

double parse_prob(const char* opt, const char* s) {
    char* end = nullptr;
    double v = std::strtod(s, &end);
    if (!end || *end || !(v >= 0.0 && v <= 1.0)) {
        usage(std::string(opt) + " expects a probability in [0, 1], not '" + s + "'");
    }
    return v;
}

// The options of argv[1 ..]; a loaded job's (file) names no --stim, --outputs or --vcd.
Options parse(int argc, char** argv, bool file) {
    Options o;
    for (int i = 1; i < argc; ++i) {
        std::string a = argv[i];
        if (a.rfind("+verilator", 0) == 0) continue;  // Verilator's own plusargs
        if (i + 1 >= argc) usage("missing value after " + a);
        if (!file && (a == "--stim" || a == "--outputs" || a == "--vcd"))
            usage(a + " is not an option of a loaded job (its stimulus and outputs are the caller's memory)");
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
        } else usage("unknown option " + a);
    }
    if (file && o.stim.empty()) usage("--stim FILE is required");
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
// inputs are held; a range's (CUBISIM2, or a loaded job's) follow from each
// vector's position in the range, so that a job holds only its expected
// codes and its order (12 bytes a vector, 20 with outputs: on some virtual
// machines a page faulted in afresh costs more than the vectors it holds
// take to simulate).
struct Stimulus {
    uint64_t count = 0;
    bool range = false;
    uint64_t first = 0;                  // a range's first input code
    const uint64_t* expected = nullptr;  // in the streamed order: held, or the caller's
    Buffer<uint64_t> held;               // the expected codes, when not the caller's
    Buffer<uint64_t> x;                  // x and material: a given file's only
    Buffer<uint32_t> material;
    Buffer<uint32_t> order;              // the position of each streamed vector (empty: the range's order)

    uint64_t position(uint64_t i) const { return order.empty() ? i : order[i]; }
    uint64_t x_at(uint64_t i) const { return range ? first + position(i) / HARNESS_N_MATERIALS : x[i]; }
    uint32_t material_at(uint64_t i) const {
        return range ? uint32_t(position(i) % HARNESS_N_MATERIALS) : material[i];
    }

    void check_range() const {
        if (count == 0) fail("the stimulus holds no vectors");
        if ((first & ~X_MASK) || ((first + (count - 1) / HARNESS_N_MATERIALS) & ~X_MASK))
            fail("the range from x code " + std::to_string(first) + " (" + std::to_string(count) +
                 " vectors) does not fit " + std::to_string(HARNESS_X_WIDTH) + " bits");
    }

    // Stream in a random order (a seeded Fisher-Yates permutation of the
    // positions), the held arrays gathered into it. Drawn on the 4-byte
    // positions alone and then gathered, it took 0.6 of the time of swapping
    // the 8-byte positions and the expected codes at each draw (6.3 against
    // 10.2 ms for 2^20 vectors here: a range's arrays outgrow the caches).
    void shuffle(uint64_t seed) {
        if (count > UINT32_MAX) fail("--shuffle takes at most 2^32 - 1 vectors, not " + std::to_string(count));
        order = Buffer<uint32_t>(count);
        for (uint64_t i = 0; i < count; ++i) order[i] = uint32_t(i);
        Rng draw(seed ^ 0x5bd1e9955bd1e995ull);
        for (uint64_t i = count - 1; i > 0; --i) {
            // Lemire's multiply-shift: an index in 0 .. i, as good as the draw's top bits.
            const uint64_t j = (uint64_t)(((unsigned __int128)draw.next() * (i + 1)) >> 64);
            std::swap(order[i], order[j]);
        }
        Buffer<uint64_t> ex(count);
        for (uint64_t i = 0; i < count; ++i) ex[i] = expected[order[i]];
        held = std::move(ex);
        expected = held.data();
        if (!range) {
            Buffer<uint64_t> xs(count);
            Buffer<uint32_t> ms(count);
            for (uint64_t i = 0; i < count; ++i) {
                xs[i] = x[order[i]];
                ms[i] = material[order[i]];
            }
            x = std::move(xs);
            material = std::move(ms);
        }
    }
};

Stimulus load(const std::string& path) {
    FILE* f = std::fopen(path.c_str(), "rb");
    if (!f) fail("cannot open stimulus file " + path + ": " + std::strerror(errno));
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
        s.held = Buffer<uint64_t>(s.count);
        s.expected = s.held.data();
        if (given) {
            s.x = Buffer<uint64_t>(s.count);
            s.material = Buffer<uint32_t>(s.count);
            ok = std::fread(s.x.data(), sizeof(uint64_t), s.count, f) == s.count
                 && std::fread(s.held.data(), sizeof(uint64_t), s.count, f) == s.count
                 && std::fread(s.material.data(), sizeof(uint32_t), s.count, f) == s.count;
        } else {
            s.first = head[1];
            ok = std::fread(s.held.data(), sizeof(uint64_t), s.count, f) == s.count;
        }
    }
    std::fclose(f);
    if (!ok) fail(path + " is not a complete CUBISIM1 or CUBISIM2 stimulus file");
    if (s.count == 0) fail(path + " holds no vectors");
    if (s.range) s.check_range();
    for (uint64_t i = 0; i < (s.range ? 0 : s.count); ++i) {
        if (s.x[i] & ~X_MASK)
            fail("vector " + std::to_string(i) + ": x code " + std::to_string(s.x[i]) + " does not fit " +
                 std::to_string(HARNESS_X_WIDTH) + " bits");
        if (s.material[i] >= (uint32_t)HARNESS_N_MATERIALS)
            fail("vector " + std::to_string(i) + ": material " + std::to_string(s.material[i]) + " outside 0.." +
                 std::to_string(HARNESS_N_MATERIALS - 1));
    }
    return s;
}

uint64_t threshold(double p) {
    // Event happens when a 32-bit random draw is below the threshold; p = 1 always.
    if (p >= 1.0) return uint64_t(1) << 32;
    return (uint64_t)(p * 4294967296.0);
}

}  // namespace

// One job: the stimulus streamed through a fresh model. Reports go to
// `report`, the summary line to `summary`; with `outputs`, what the unit
// delivered for each vector (the last repeat's) in the stimulus's order.
int run(const Options& opt, Stimulus& st, FILE* report, FILE* summary, uint64_t* outputs, int argc, char** argv) {
    if (opt.shuffle) st.shuffle(opt.shuffle_seed);

    auto ctx = std::make_unique<VerilatedContext>();
    if (argc) ctx->commandArgs(argc, argv);  // a file job's plusargs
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
    const uint64_t* ex = st.expected;
    std::vector<uint64_t> accept(RING);
    // What the unit delivered for each vector (the last repeat's), in the
    // streamed order, for measuring its accuracy on its own outputs;
    // written in order here, put in the stimulus's after the loop (a store
    // to a random place per vector slowed the loop by half).
    const bool record = outputs != nullptr;
    Buffer<uint64_t> got(record ? st.count : 0);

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
    timespec c0, c1;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c0);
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
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &c1);
    const double cpu_secs = double(c1.tv_sec - c0.tv_sec) + 1e-9 * double(c1.tv_nsec - c0.tv_nsec);
    top->final();
#if HARNESS_TRACE
    if (tfp) tfp->close();
#endif

    if (record && out_idx < st.count)  // a run that ended early: what never came out reads 0
        std::fill(got.data() + out_idx, got.data() + st.count, uint64_t(0));
    if (record) {
        if (st.order.empty()) std::copy(got.data(), got.data() + got.size(), outputs);
        else
            for (uint64_t i = 0; i < got.size(); ++i) outputs[st.order[i]] = got[i];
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

    std::fprintf(summary, "{\"ok\": %s, \"vectors\": %" PRIu64 ", \"total\": %" PRIu64 ", \"mismatches\": %" PRIu64
                ", \"cycles\": %" PRIu64 ", \"seconds\": %.9f, \"cpu_seconds\": %.9f, \"vectors_per_second\": %.1f",
                ok ? "true" : "false", out_idx, total, mismatches, cycle, secs, cpu_secs,
                secs > 0 ? out_idx / secs : 0.0);
    if (min_lat == UINT64_MAX) std::fprintf(summary, ", \"min_latency\": null, \"max_latency\": null");
    else std::fprintf(summary, ", \"min_latency\": %" PRIu64 ", \"max_latency\": %" PRIu64, min_lat, max_lat);
    std::fprintf(summary, ", \"resets\": %" PRIu64 ", \"resent_after_reset\": %" PRIu64 ", \"protocol_errors\": %" PRIu64,
                resets, lost_in_reset, protocol_errors);
    if (first_protocol.empty()) std::fprintf(summary, ", \"protocol_error\": null");
    else {
        std::fprintf(summary, ", \"protocol_error\": \"");
        for (char c : first_protocol) {
            if (c == '"' || c == '\\') std::fputc('\\', summary);
            std::fputc(c, summary);
        }
        std::fprintf(summary, "\"");
    }
    if (have_first)
        std::fprintf(summary, ", \"first_mismatch\": {\"index\": %" PRIu64 ", \"position\": %" PRIu64 ", \"material\": %" PRIu64
                    ", \"x\": %" PRIu64 ", \"expected\": %" PRIu64 ", \"got\": %" PRIu64 ", \"cycle\": %" PRIu64 "}",
                    f_index, f_pos, f_mat, f_x, f_exp, f_got, f_cycle);
    else std::fprintf(summary, ", \"first_mismatch\": null");
    std::fprintf(summary, "}\n");
    std::fflush(summary);
    return ok ? 0 : 1;
}

// The loaded job's entry points (the only symbols a shared build exports).
#define HARNESS_EXPORT extern "C" __attribute__((visibility("default")))

// Runs the job of `options` (tab-separated) on the exhaustive range of
// `count` vectors from input code `first`, `expected` its expected codes
// and `outputs` (null: none) where its outputs go, both in the range's
// order. `*text` is its report lines and summary, or "harness: " and why it
// could not run (status 2); the caller frees it (cubispec_harness_free).
// Status 0: every vector matched and the protocol held; 1: it did not.
HARNESS_EXPORT int cubispec_harness_job(const char* options, const uint64_t* expected, uint64_t count,
                                        uint64_t first, uint64_t* outputs, char** text) {
    size_t size = 0;
    FILE* out = open_memstream(text, &size);
    if (!out) return 2;
    int status = 2;
    try {
        std::vector<std::string> args{"harness"};
        for (const char* p = options; *p;) {
            const char* tab = std::strchr(p, '\t');
            args.emplace_back(p, tab ? tab - p : std::strlen(p));
            p = tab ? tab + 1 : p + std::strlen(p);
        }
        std::vector<char*> av;
        for (auto& a : args) av.push_back(a.data());
        const Options opt = parse(int(av.size()), av.data(), false);
        Stimulus st;
        st.count = count;
        st.range = true;
        st.first = first;
        st.expected = expected;
        st.check_range();
        status = run(opt, st, out, out, outputs, 0, nullptr);
    } catch (const std::exception& e) {  // a Failure, or memory the job could not have
        std::fprintf(out, "harness: %s\n", e.what());
    }
    std::fclose(out);
    return status;
}

HARNESS_EXPORT void cubispec_harness_free(char* text) { std::free(text); }

int main(int argc, char** argv) {
    // Freed memory stays in the process (no mmap'd chunks, no trimming): a
    // page faulted in afresh costs more than the vector it holds on some
    // virtual machines.
    mallopt(M_MMAP_MAX, 0);
    mallopt(M_TRIM_THRESHOLD, INT32_MAX);
    try {
        const Options opt = parse(argc, argv, true);
        Stimulus st = load(opt.stim);
        std::vector<uint64_t> got(opt.outputs.empty() ? 0 : st.count);
        const int status = run(opt, st, stderr, stdout, opt.outputs.empty() ? nullptr : got.data(), argc, argv);
        if (!opt.outputs.empty()) {
            std::FILE* f = std::fopen(opt.outputs.c_str(), "wb");
            if (!f || std::fwrite(got.data(), sizeof(uint64_t), got.size(), f) != got.size() || std::fclose(f) != 0)
                fail("cannot write " + opt.outputs + ": " + std::strerror(errno));
        }
        return status;
    } catch (const Failure& e) {
        std::fprintf(stderr, "harness: %s\n%s", e.what(), e.usage ? USAGE : "");
        return 2;
    }
}
