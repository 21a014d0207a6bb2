/*
 * modicas-kin - the PA10-6C kinematics of firmware/kin on the command line.
 *
 * What it is for: checking a pose or a velocity command by hand, and giving
 * scripts and tests the firmware's own answer (the same C code the cycle
 * runs, not a re-implementation). One subcommand, one JSON object on stdout.
 *
 *   modicas-kin fk Q1 Q2 Q3 Q4 Q5 Q6                      [--tcp X Y Z RX RY RZ]
 *   modicas-kin ikvel --method dls|adjoint Q1..Q6 VX VY VZ WX WY WZ
 *                     [--tcp ...] [--lambda0 L --wt W] [--qdot-max D --v-max V]
 *
 * Units: millimetres and degrees at this edge only (arguments and output),
 * SI (metres, radians) everywhere inside: values are converted where the
 * arguments are handed to firmware/kin and where the JSON is written, and
 * nowhere else. The damping
 * parameters and det J stay in SI (m^2, m^3) because they are properties of
 * J in metres and have no millimetre form anyone would recognise.
 *
 * Exit codes: 0 success; 2 bad input (one line on stderr); 1 the kinematics
 * refused a valid-looking input (one line on stderr naming the call).
 */
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "kin/kin_ik.h"
#include "kin/pa10_kin.h"

namespace {

constexpr int kExitOk = 0;
constexpr int kExitFailed = 1;
constexpr int kExitUsage = 2;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kRadToDeg = 180.0 / kPi;
constexpr double kMmToM = 1e-3;
constexpr double kMToMm = 1e3;

const char *const kExitFooter =
    "Exit codes: 0 success; 1 the kinematics refused the input (e.g. DLS with\n"
    "lambda0 = 0 at a singular pose); 2 bad input (wrong number of values, not a\n"
    "finite number, unknown method or option). Errors are one line on stderr.\n"
    "Negative numbers need no '--': fk 0 15 100 0 -25 0 works.";

/* ordered_json: keys in the order of the specification, not sorted. */
using json = nlohmann::ordered_json;

/* A failure after parsing: message for stderr and the exit code. */
struct ToolError {
    int code;
    std::string message;
};

/* Every number on the command line must be finite: strtod accepts "nan" and
 * "inf", and "1e999" overflows to inf, none of which is a joint angle. The
 * validators run on the text before CLI11 converts it, so the message names
 * the option and the offending value. */
std::string check_number(const std::string &s, double *x)
{
    if (!CLI::detail::lexical_cast(s, *x))
        return "not a number: '" + s + "'";
    if (!std::isfinite(*x))
        return "not a finite number: '" + s + "'";
    return std::string();
}

const CLI::Validator kFinite(
    [](std::string &s) {
        double x = 0.0;
        return check_number(s, &x);
    },
    "", "FINITE");

const CLI::Validator kNonNegative(
    [](std::string &s) {
        double x = 0.0;
        std::string err = check_number(s, &x);
        if (err.empty() && !(x >= 0.0))
            err = "must be >= 0, got '" + s + "'";
        return err;
    },
    "", "NONNEGATIVE");

const CLI::Validator kPositive(
    [](std::string &s) {
        double x = 0.0;
        std::string err = check_number(s, &x);
        if (err.empty() && !(x > 0.0))
            err = "must be > 0, got '" + s + "'";
        return err;
    },
    "", "POSITIVE");

/*
 * CLI11 2.1 takes "-" followed by a digit for a number (so "-25" works as a
 * positional) but "-" followed by anything else for an option, so "-.5" and
 * "-inf" end up as unknown options and the error speaks of a missing value.
 * After a failed parse this looks for such a token and adds what probably
 * happened to CLI11's message. It only explains; it never changes what was
 * parsed.
 */
std::string dash_number_hint(int argc, char **argv, const std::string &msg)
{
    for (int i = 1; i < argc; i++) {
        const std::string a = argv[i];
        if (a.size() < 2 || a[0] != '-' || (a[1] >= '0' && a[1] <= '9'))
            continue;
        if (msg.find("'" + a + "'") != std::string::npos)
            continue;  /* the message already names it */
        double x = 0.0;
        if (!CLI::detail::lexical_cast(a, x))
            continue;
        if (!std::isfinite(x))
            return "'" + a + "' is not a finite number";
        return "'" + a + "' reads as an option: write a digit after the minus (e.g. -0.5)";
    }
    return std::string();
}

/* The app whose help was asked for with -h/--help on a command line that
 * failed to parse for another reason: the subcommand named first, else the
 * top level; nullptr if no help flag precedes a "--". */
CLI::App *help_requested(CLI::App &app, int argc, char **argv)
{
    CLI::App *target = &app;
    bool asked = false;
    for (int i = 1; i < argc; i++) {
        const std::string a = argv[i];
        if (a == "--")
            break;
        if (a == "-h" || a == "--help")
            asked = true;
        else if (target == &app && (a == "fk" || a == "ikvel"))
            target = app.get_subcommand(a);
    }
    return asked ? target : nullptr;
}

/* A default value for --help, as short as printf's %g. */
std::string fmt_default(double v)
{
    std::ostringstream os;
    os << v;
    return os.str();
}

/* ---- options shared by the subcommands ---------------------------------- */

struct ToolOpts {
    std::vector<double> tcp;   /* X Y Z [mm], RX RY RZ [deg]; empty: identity */
};

void add_tcp_option(CLI::App *sub, ToolOpts *o)
{
    sub->add_option("--tcp", o->tcp,
                    "tool transform ee_T_tcp: X Y Z [mm] RX RY RZ [deg],\n"
                    "R = Rz(RZ) Ry(RY) Rx(RX); default: TCP = flange")
        ->expected(6)
        ->allow_extra_args(false)
        ->check(kFinite)
        ->type_name("X Y Z RX RY RZ");
}

/* Kinematic parameters from the data sheet plus the tool, in SI. */
pa10_kin_params parse_kin_params(const ToolOpts &o)
{
    pa10_kin_params kp;
    pa10_kin_params_default(&kp);
    if (!o.tcp.empty())
        pa10_kin_set_tcp(&kp, o.tcp[0] * kMmToM, o.tcp[1] * kMmToM, o.tcp[2] * kMmToM,
                         o.tcp[3] * kDegToRad, o.tcp[4] * kDegToRad, o.tcp[5] * kDegToRad);
    return kp;
}

pa10_fk compute_fk(const pa10_kin_params &kp, const std::vector<double> &q_deg)
{
    double q[PA10_NJ];
    for (int i = 0; i < PA10_NJ; i++)
        q[i] = q_deg[static_cast<size_t>(i)] * kDegToRad;
    pa10_fk fk;
    if (pa10_fk_compute(&kp, q, &fk) != KIN_OK)
        throw ToolError{kExitUsage, "pa10_fk_compute: joint angles not finite"};
    return fk;
}

/* ---- output --------------------------------------------------------------- */

json to_json_mat3(const kin_mat3 &R)
{
    json rows = json::array();
    for (const auto &row : R.m)
        rows.push_back({row[0], row[1], row[2]});
    return rows;
}

json to_json_mm(const kin_vec3 &p)
{
    return {p.v[0] * kMToMm, p.v[1] * kMToMm, p.v[2] * kMToMm};
}

json to_json_fk(const pa10_kin_params &kp, const pa10_fk &fk)
{
    const kin_pose &T = fk.base_T_tcp;
    kin_quat quat;
    kin_rot_to_quat(&T.R, &quat);
    double roll = 0.0, pitch = 0.0, yaw = 0.0;
    kin_rot_to_rpy(&T.R, &roll, &pitch, &yaw);
    pa10_singularity sg;
    pa10_singularities(&kp, &fk, &sg);

    json out;
    out["p_mm"] = to_json_mm(T.p);
    out["R"] = to_json_mat3(T.R);
    out["quat_wxyz"] = {quat.w, quat.x, quat.y, quat.z};
    out["rpy_deg"] = {roll * kRadToDeg, pitch * kRadToDeg, yaw * kRadToDeg};
    out["detJ"] = sg.det;                       /* [m^3], rows [v; w] */
    out["manipulability"] = sg.manipulability;  /* [m^3] */
    out["singular"] = {{"arm", sg.arm != 0}, {"wrist", sg.wrist != 0},
                       {"shoulder", sg.shoulder != 0}};
    out["distance"] = {{"arm_deg", sg.dist_arm * kRadToDeg},
                       {"wrist_deg", sg.dist_wrist * kRadToDeg},
                       {"shoulder_mm", sg.dist_shoulder * kMToMm}};
    return out;
}

const char *status_name(int rc)
{
    switch (rc) {
    case KIN_OK: return "KIN_OK";
    case KIN_EINVAL: return "KIN_EINVAL (argument or result not finite, e.g. a twist too large)";
    case KIN_ENOTPD: return "KIN_ENOTPD (matrix not positive definite)";
    case KIN_ESINGULAR: return "KIN_ESINGULAR (configuration the method does not handle)";
    }
    return "unknown status";
}

const char *adjoint_case_name(kin_adjoint_case k)
{
    switch (k) {
    case ADJ_ZERO: return "zero";
    case ADJ_EXACT: return "exact";
    case ADJ_RESTRICTED: return "restricted";
    case ADJ_TYPE_A: return "type_a";
    case ADJ_TYPE_B: return "type_b";
    }
    return "unknown";
}

json to_json_qdot(const kin_vec6 &qd)
{
    json a = json::array();
    for (double v : qd.v)
        a.push_back(v * kRadToDeg);
    return a;
}

/* ---- fk -------------------------------------------------------------------- */

struct FkCmd {
    ToolOpts tool;
    std::vector<double> q_deg;
};

void setup_fk(CLI::App &app, FkCmd *c)
{
    CLI::App *sub = app.add_subcommand(
        "fk", "forward kinematics of the TCP: pose, det J, singularities");
    sub->add_option("Q", c->q_deg, "joint angles S1 S2 E1 W1 W2 W3 [deg]")
        ->required()
        ->expected(6)
        ->allow_extra_args(false)
        ->check(kFinite)
        ->type_name("DEG");
    add_tcp_option(sub, &c->tool);
    sub->footer(
        "Prints {p_mm, R, quat_wxyz, rpy_deg, detJ, manipulability, singular,\n"
        "distance}: p_mm [mm] and R (base_R_tcp, row-major) of the TCP (the\n"
        "flange without --tcp); rpy_deg = [roll, pitch, yaw] with\n"
        "R = Rz(yaw) Ry(pitch) Rx(roll); detJ [m^3] of J with rows [v; w] (6.24);\n"
        "manipulability = sqrt(det(J J^T)) [m^3] (6.33); singular flags within\n"
        "1e-6 rad / 1e-6 m; distance: E1 and W2 from 0 or 180 [deg], wrist\n"
        "centre from the S1 axis [mm].\n\n" +
        std::string(kExitFooter));
}

json run_fk(const FkCmd &c)
{
    const pa10_kin_params kp = parse_kin_params(c.tool);
    return to_json_fk(kp, compute_fk(kp, c.q_deg));
}

/* ---- ikvel ------------------------------------------------------------------ */

struct IkvelCmd {
    ToolOpts tool;
    std::string method;
    std::vector<double> q_deg;
    std::vector<double> twist;     /* VX VY VZ [mm/s], WX WY WZ [deg/s] */
    CLI::Option *lambda0 = nullptr, *wt = nullptr, *qdot_max = nullptr, *v_max = nullptr;
    double lambda0_v = 0.0, wt_v = 0.0, qdot_max_v = 0.0, v_max_v = 0.0;
};

void setup_ikvel(CLI::App &app, IkvelCmd *c)
{
    kin_dls_params dp;
    kin_dls_params_default(&dp);
    kin_adjoint_params ap;
    kin_adjoint_params_default(&ap);

    CLI::App *sub = app.add_subcommand(
        "ikvel", "inverse differential kinematics: joint rates for a TCP twist");
    sub->add_option("--method", c->method, "dls (thesis 6.3) or adjoint (thesis 6.4)")
        ->required()
        ->check(CLI::IsMember({"dls", "adjoint"}))
        ->type_name("METHOD");
    sub->add_option("Q", c->q_deg, "joint angles S1 S2 E1 W1 W2 W3 [deg]")
        ->required()
        ->expected(6)
        ->allow_extra_args(false)
        ->check(kFinite)
        ->type_name("DEG");
    sub->add_option("TWIST", c->twist,
                    "twist of the TCP in the base frame: VX VY VZ [mm/s] WX WY WZ [deg/s]")
        ->required()
        ->expected(6)
        ->allow_extra_args(false)
        ->check(kFinite)
        ->type_name("NUM");
    add_tcp_option(sub, &c->tool);

    c->lambda0 = sub->add_option("--lambda0", c->lambda0_v,
                                 "DLS: damping at the singularity lambda0 of (6.34) [SI, J in m]; "
                                 "default " + fmt_default(dp.lambda0))
                     ->check(kNonNegative)
                     ->type_name("L");
    c->wt = sub->add_option("--wt", c->wt_v,
                            "DLS: manipulability threshold w_t of (6.34) [m^3], > 0; default " +
                                fmt_default(dp.w_t))
                ->check(kPositive)
                ->type_name("W");
    c->qdot_max = sub->add_option("--qdot-max", c->qdot_max_v,
                                  "adjoint: theta_dot_max of (6.52) [deg/s]; default " +
                                      fmt_default(ap.qdot_max * kRadToDeg))
                      ->check(kPositive)
                      ->type_name("DEG_S");
    c->v_max = sub->add_option("--v-max", c->v_max_v,
                               "adjoint: v_max of (6.52) [mm/s], the norm of the twist in\n"
                               "m/s and rad/s, times 1000; default " +
                                   fmt_default(ap.v_max * kMToMm))
                   ->check(kPositive)
                   ->type_name("MM_S");
    sub->footer(
        "Prints {qdot_deg_s, lambda, detJ} and for adjoint also {case, sigma, b}.\n"
        "qdot_deg_s: joint rates [deg/s]; detJ [m^3] (rows [v; w]).\n"
        "lambda: the DLS damping of (6.34) that was used; null for adjoint, which\n"
        "  has no damping (null, not 0, so that a script cannot mistake it for an\n"
        "  undamped DLS).\n"
        "case: exact (J^-1 x, 6.53), restricted (speed cut by 6.52/6.54),\n"
        "  type_a / type_b (at the wrist singularity, 6.65 / 6.66), zero (x = 0).\n"
        "sigma: the sign variable of (6.40); b: the speed variable of (6.40), in\n"
        "  SI (x in m/s and rad/s, adj(J) of J in metres).\n\n" +
        std::string(kExitFooter));
}

json run_ikvel(const IkvelCmd &c)
{
    const bool dls = c.method == "dls";
    /* An option for the other method would be silently ignored: refuse it. */
    if (dls && (c.qdot_max->count() > 0 || c.v_max->count() > 0))
        throw ToolError{kExitUsage, "--qdot-max and --v-max apply to --method adjoint only"};
    if (!dls && (c.lambda0->count() > 0 || c.wt->count() > 0))
        throw ToolError{kExitUsage, "--lambda0 and --wt apply to --method dls only"};

    const pa10_kin_params kp = parse_kin_params(c.tool);
    const pa10_fk fk = compute_fk(kp, c.q_deg);
    kin_vec6 x;
    for (int i = 0; i < 3; i++) {
        x.v[i] = c.twist[static_cast<size_t>(i)] * kMmToM;
        x.v[i + 3] = c.twist[static_cast<size_t>(i + 3)] * kDegToRad;
    }

    json out;
    kin_vec6 qd;
    if (dls) {
        kin_dls_params dp;
        kin_dls_params_default(&dp);
        if (c.lambda0->count() > 0)
            dp.lambda0 = c.lambda0_v;
        if (c.wt->count() > 0)
            dp.w_t = c.wt_v;
        double lambda = 0.0;
        const int rc = pa10_ik_dls(&kp, &fk, PA10_POINT_TCP, &dp, &x, &qd, &lambda);
        if (rc == KIN_ENOTPD)
            throw ToolError{kExitFailed, "pa10_ik_dls: J J^T + lambda I not positive definite "
                                         "(lambda = 0 at a singular pose; raise --lambda0)"};
        if (rc != KIN_OK)
            throw ToolError{kExitFailed, std::string("pa10_ik_dls: ") + status_name(rc)};
        out["qdot_deg_s"] = to_json_qdot(qd);
        out["lambda"] = lambda;
        out["detJ"] = pa10_det_jacobian(&kp, &fk);
    } else {
        kin_adjoint_params ap;
        kin_adjoint_params_default(&ap);
        if (c.qdot_max->count() > 0)
            ap.qdot_max = c.qdot_max_v * kDegToRad;
        if (c.v_max->count() > 0)
            ap.v_max = c.v_max_v * kMmToM;
        kin_adjoint_info info;
        const int rc = pa10_ik_adjoint(&kp, &fk, PA10_POINT_TCP, &ap, &x, &qd, &info);
        if (rc != KIN_OK)
            throw ToolError{kExitFailed, std::string("pa10_ik_adjoint: ") + status_name(rc)};
        out["qdot_deg_s"] = to_json_qdot(qd);
        out["lambda"] = nullptr;
        out["detJ"] = pa10_det_jacobian(&kp, &fk);
        out["case"] = adjoint_case_name(info.kind);
        out["sigma"] = info.sigma;
        out["b"] = info.b;
    }
    return out;
}

/* CLI11's messages can span lines; the contract is one line on stderr. */
std::string one_line(std::string s)
{
    while (!s.empty() && (s.back() == '\n' || s.back() == ' '))
        s.pop_back();
    for (char &ch : s)
        if (ch == '\n' || ch == '\r')
            ch = ' ';
    return s;
}

int fail(int code, const std::string &msg)
{
    std::fprintf(stderr, "modicas-kin: %s\n", one_line(msg).c_str());
    return code;
}

} // namespace

int main(int argc, char **argv)
{
    CLI::App app{"modicas-kin: PA10-6C kinematics of firmware/kin (thesis chapter 6).\n"
                 "Millimetres and degrees on the command line and in the JSON output,\n"
                 "one JSON object on stdout. Examples:\n"
                 "  modicas-kin fk 0 15 100 0 -25 0\n"
                 "  modicas-kin fk 0 15 100 0 -25 0 --tcp 0 0 100 0 0 0\n"
                 "  modicas-kin ikvel --method adjoint 0 15 100 0 -25 0  10 0 0 0 0 0\n"
                 "Run 'modicas-kin fk --help' or 'modicas-kin ikvel --help' for the fields."};
    app.name("modicas-kin");
    app.require_subcommand(1);
    app.footer(kExitFooter);

    FkCmd fk_cmd;
    IkvelCmd ikvel_cmd;
    setup_fk(app, &fk_cmd);
    setup_ikvel(app, &ikvel_cmd);

    try {
        app.parse(argc, argv);
    } catch (const CLI::CallForHelp &e) {
        return app.exit(e);  /* help on stdout, exit 0 */
    } catch (const CLI::CallForAllHelp &e) {
        return app.exit(e);
    } catch (const CLI::ParseError &e) {
        /* CLI11 checks the argument counts before it looks at the help flag,
         * so "fk 1 2 --help" would fail; asking for help wins. */
        if (CLI::App *sub = help_requested(app, argc, argv)) {
            std::cout << (sub == &app ? app.help() : sub->help(app.get_name()));
            return kExitOk;
        }
        const std::string msg = e.what();
        const std::string hint = dash_number_hint(argc, argv, msg);
        return fail(kExitUsage, hint.empty() ? msg : msg + " (" + hint + ")");
    }

    try {
        json out;
        if (app.got_subcommand("fk"))
            out = run_fk(fk_cmd);
        else
            out = run_ikvel(ikvel_cmd);
        std::cout << out.dump() << '\n';  /* one line: one object per call */
        std::cout.flush();
        if (!std::cout)
            return fail(kExitFailed, "writing stdout failed");
    } catch (const ToolError &e) {
        return fail(e.code, e.message);
    }
    return kExitOk;
}
