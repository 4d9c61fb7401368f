// The peer benchmark: the same layouts as yaks-rs's `sim` benchmarks, stepped by Enki
// (https://github.com/enki-community/enki, Debian's libenki-dev) with its Khepera model (or its
// e-puck, whose IR sensors see farther) and their 8 IR sensors, at 100 ms steps, each robot
// driven by yaks-rs's Braitenberg avoider (src/controller/braitenberg.rs: the same weights,
// cruise speed and clamp).
//
// Usage: enki-bench LAYOUT STEPS [khepera|epuck]
//   LAYOUT: the text of `cargo run --release --example enki_layout -- WORLD [ROBOTS]`
//   (format in tools/enki-bench/layout.rs: mm and degrees; Enki works in cm and radians).
// Prints one line: robots, steps, CPU seconds of the stepping loop, robot-steps per CPU
// second, and the robots' mean distance travelled (mm), so a run that got stuck shows.
// Build: g++ -O2 -o enki-bench enki_bench.cpp -lenki   (tools/bench-peer.py does it).

#include <enki/PhysicalEngine.h>
#include <enki/robots/e-puck/EPuck.h>
#include <enki/robots/khepera/Khepera.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace {

// yaks-rs's Braitenberg avoider (src/controller/braitenberg.rs), Khepera sensor order.
const double CRUISE = 0.4;
const double LEFT[8] = {0.3, 0.5, 0.7, -1.6, -1.0, -0.5, 0.0, 0.0};
const double RIGHT[8] = {-0.5, -1.0, -1.4, 0.7, 0.5, 0.3, 0.0, 0.0};
// yaks-rs's full speed: a controller output of 0.5 is 10 units of 8.333 mm/s (src/robot.rs).
const double FULL_SPEED_CM_S = 10 * 0.8333;
const double OBSTACLE_HEIGHT_CM = 5.0;

// A robot: its body, its IR sensors in Khepera order (left, front-left 45, front-left,
// front-right, front-right 45, right, back right, back left), and the reading that stands for
// 1 (yaks-rs divides its raw readings by 1023).
struct Bot {
    Enki::DifferentialWheeled* body;
    const Enki::IRSensor* ir[8];
    double ir_full;
};

// A robot `r` whose sensor `order[i]` is Khepera's sensor i, with full reading `full`.
template <class R>
Bot bot(R* r, const int (&order)[8], double full) {
    const Enki::IRSensor* own[8] = {&r->infraredSensor0, &r->infraredSensor1, &r->infraredSensor2,
                                    &r->infraredSensor3, &r->infraredSensor4, &r->infraredSensor5,
                                    &r->infraredSensor6, &r->infraredSensor7};
    Bot b{r, {}, full};
    for (int i = 0; i < 8; ++i) b.ir[i] = own[order[i]];
    return b;
}

// Enki's Khepera reads on the real Khepera's raw scale (about 780 at contact, 0 to 1023).
Bot khepera() {
    static const int order[8] = {0, 1, 2, 3, 4, 5, 6, 7};
    return bot(new Enki::Khepera, order, 1023.0);
}

// Enki's e-puck numbers its sensors clockwise from front-right, and reads up to about 3700.
Bot epuck() {
    static const int order[8] = {5, 6, 7, 0, 1, 2, 3, 4};
    return bot(new Enki::EPuck, order, 3731.0);
}

double cpu_s() {
    timespec t;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return t.tv_sec + t.tv_nsec * 1e-9;
}

[[noreturn]] void fail(const std::string& message) {
    std::cerr << "enki-bench: " << message << "\n";
    std::exit(2);
}

}  // namespace

int main(int argc, char** argv) {
    if (argc != 3 && argc != 4) fail("usage: enki-bench LAYOUT STEPS [khepera|epuck]");
    std::string robot = argc == 4 ? argv[3] : "khepera";
    if (robot != "khepera" && robot != "epuck") fail("the robot is khepera or epuck, not " + robot);
    Bot (*make)() = robot == "epuck" ? epuck : khepera;
    std::ifstream in(argv[1]);
    if (!in) fail(std::string("cannot read ") + argv[1]);
    long steps = std::atol(argv[2]);
    if (steps <= 0) fail("STEPS must be a positive number");

    Enki::World* world = nullptr;
    std::vector<Bot> robots;
    std::string line;
    int line_no = 0;
    while (std::getline(in, line)) {
        ++line_no;
        std::istringstream words(line);
        std::string kind;
        words >> kind;
        double a, b, c, d, e;
        if (kind == "arena" && words >> a >> b) {
            world = new Enki::World(a / 10, b / 10);
        } else if (!world) {
            fail("line " + std::to_string(line_no) + ": the first line must be `arena W H`");
        } else if (kind == "rect" && words >> a >> b >> c >> d >> e) {
            auto* o = new Enki::PhysicalObject;
            o->setRectangular(c / 10, d / 10, OBSTACLE_HEIGHT_CM, -1);  // negative mass: fixed
            o->pos = Enki::Point(a / 10, b / 10);
            o->angle = e * M_PI / 180;
            world->addObject(o);
        } else if (kind == "cylinder" && words >> a >> b >> c) {
            auto* o = new Enki::PhysicalObject;
            o->setCylindric(c / 10, OBSTACLE_HEIGHT_CM, -1);
            o->pos = Enki::Point(a / 10, b / 10);
            world->addObject(o);
        } else if (kind == "robot" && words >> a >> b >> c) {
            Bot bot = make();
            bot.body->pos = Enki::Point(a / 10, b / 10);
            bot.body->angle = c * M_PI / 180;
            world->addObject(bot.body);
            robots.push_back(bot);
        } else {
            fail("line " + std::to_string(line_no) + ": not a layout statement: " + line);
        }
    }
    if (robots.empty()) fail("no robot in the layout");

    std::vector<double> travelled_cm(robots.size(), 0.0);
    std::vector<Enki::Point> before(robots.size());
    double t0 = cpu_s();
    for (long s = 0; s < steps; ++s) {
        for (const Bot& bot : robots) {
            double l = CRUISE, r = CRUISE;
            for (int j = 0; j < 8; ++j) {
                double p = std::fmin(bot.ir[j]->getValue() / bot.ir_full, 1.0);
                l += LEFT[j] * p;
                r += RIGHT[j] * p;
            }
            bot.body->leftSpeed = std::fmax(-0.5, std::fmin(0.5, l)) * 2 * FULL_SPEED_CM_S;
            bot.body->rightSpeed = std::fmax(-0.5, std::fmin(0.5, r)) * 2 * FULL_SPEED_CM_S;
        }
        for (std::size_t i = 0; i < robots.size(); ++i) before[i] = robots[i].body->pos;
        world->step(0.1);
        for (std::size_t i = 0; i < robots.size(); ++i) travelled_cm[i] += (robots[i].body->pos - before[i]).norm();
    }
    double cpu = cpu_s() - t0;
    double total_cm = 0;
    for (double d : travelled_cm) total_cm += d;
    std::printf("robots %zu steps %ld cpu_s %.4f robot_steps_per_s %.0f mean_travel_mm %.1f\n", robots.size(), steps,
                cpu, robots.size() * double(steps) / cpu, 10 * total_cm / robots.size());
    delete world;
    return 0;
}
