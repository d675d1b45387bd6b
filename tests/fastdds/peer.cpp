// Fast DDS twin of tests/python/ros_peer.py: an eProsima Fast DDS 2.x participant (the
// DDS under rmw_fastrtps, ROS 2's default middleware) that talks to the running
// `hybrid-smc sim` + `hybrid-smc controller` exactly as `ros2 topic pub` / rclcpp on
// rmw_fastrtps would (topics rt/..., types pkg::msg::dds_::Type_, reliable volatile
// keep-last-10 setpoints; services rq/...Request / rr/...Reply with the request id in the
// sample identity / related sample identity), and asserts:
//
//   1. /joint_states (URDF names), /wrench and /hybrid_smc/state arrive;
//   2. after a force setpoint (std_msgs/Float64) and a position setpoint
//      (geometry_msgs/PointStamped), λ and the tool position from /hybrid_smc/state
//      converge and stay converged for 0.5 s of sim time (thresholds of ros_peer.py),
//      and |force| on /wrench agrees;
//   3. the simulator's /constrained_arm_sim/reset (std_srvs/srv/Trigger) answers the
//      request it was sent (matched by sequence number) with success=true, and the joint
//      states restart at sim time ≈ 0 away from the converged pose. The start pose
//      itself is printed (`peer: q_start=`) and checked by tests/e2e/fastdds_peer.sh
//      with the URDF forward kinematics (`hybrid-smc model`);
//   4. the controller, faulted by the jump of the stamps (joint_states_stale), accepts
//      /hybrid_smc_controller/rearm (std_srvs/srv/Trigger, success=true) and converges
//      again from the start pose to the same setpoints.
//
// Exit 0 on success, 1 on a failed assertion, 2 on a timeout waiting for data.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastrtps/rtps/common/WriteParams.h>

#include "ros_typesPubSubTypes.h"

using namespace eprosima::fastdds::dds;
using eprosima::fastrtps::rtps::GUID_t;
using eprosima::fastrtps::rtps::SequenceNumber_t;
using eprosima::fastrtps::rtps::WriteParams;
namespace bi = builtin_interfaces::msg::dds_;
namespace stdm = std_msgs::msg::dds_;
namespace sen = sensor_msgs::msg::dds_;
namespace geo = geometry_msgs::msg::dds_;
namespace hs = hybrid_smc_msgs::msg::dds_;
namespace srv = std_srvs::srv::dds_;

namespace {

struct Args {
    double force = 15.0, x = 0.55, y = -0.02;
    double settle = 4.0, force_tol = 1.0, pos_tol = 0.005;  // as ros_peer.py
    double timeout = 45.0;  // whole run (wall clock)
    double expect_force = NAN;  // value asserted (default: --force); differs only to prove the check can fail
    std::string reset_service = "constrained_arm_sim/reset";
    std::string rearm_service = "hybrid_smc_controller/rearm";
};

using Clock = std::chrono::steady_clock;
double wall() { return std::chrono::duration<double>(Clock::now().time_since_epoch()).count(); }
double stamp(const bi::Time_& t) { return t.sec() + t.nanosec() * 1e-9; }
void sleep_ms(int ms) { std::this_thread::sleep_for(std::chrono::milliseconds(ms)); }
int64_t seq64(const SequenceNumber_t& s) { return (int64_t(s.high) << 32) | int64_t(s.low); }

std::string join(const std::vector<double>& v) {
    std::string s;
    char b[32];
    for (size_t i = 0; i < v.size(); ++i) {
        std::snprintf(b, sizeof b, "%s%.6f", i ? "," : "", v[i]);
        s += b;
    }
    return s;
}

// The ROS 2 default profile (rmw_qos_profile_default; `ros2 topic pub`, services):
// reliable, volatile, keep-last 10. Fast DDS' own writer default is transient-local,
// so every policy is set explicitly, as rmw_fastrtps does.
DataWriterQos ros_default_writer() {
    DataWriterQos q = DATAWRITER_QOS_DEFAULT;
    q.reliability().kind = RELIABLE_RELIABILITY_QOS;
    q.durability().kind = VOLATILE_DURABILITY_QOS;
    q.history().kind = KEEP_LAST_HISTORY_QOS;
    q.history().depth = 10;
    q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
    return q;
}
DataReaderQos reader_qos(bool reliable, int depth) {
    DataReaderQos q = DATAREADER_QOS_DEFAULT;
    q.reliability().kind = reliable ? RELIABLE_RELIABILITY_QOS : BEST_EFFORT_RELIABILITY_QOS;
    q.durability().kind = VOLATILE_DURABILITY_QOS;
    q.history().kind = KEEP_LAST_HISTORY_QOS;
    q.history().depth = depth;
    q.endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
    return q;
}

struct Peer {
    DomainParticipant* dp = nullptr;
    Publisher* pub = nullptr;
    Subscriber* sub = nullptr;

    template <class PST>
    Topic* topic(const std::string& name) {
        TypeSupport ts(new PST());
        ts.register_type(dp);  // same name twice: accepted
        Topic* t = dp->create_topic(name, ts.get_type_name(), TOPIC_QOS_DEFAULT);
        if (!t) { std::fprintf(stderr, "peer: cannot create topic %s\n", name.c_str()); std::exit(1); }
        return t;
    }
    template <class PST>
    DataReader* reader(const std::string& name, const DataReaderQos& q) {
        DataReader* r = sub->create_datareader(topic<PST>(name), q);
        if (!r) { std::fprintf(stderr, "peer: cannot create reader %s\n", name.c_str()); std::exit(1); }
        return r;
    }
    template <class PST>
    DataWriter* writer(const std::string& name) {
        DataWriter* w = pub->create_datawriter(topic<PST>(name), ros_default_writer());
        if (!w) { std::fprintf(stderr, "peer: cannot create writer %s\n", name.c_str()); std::exit(1); }
        return w;
    }
};

// A std_srvs/srv/Trigger client in rmw_fastrtps' layout: rq/<service>Request,
// rr/<service>Reply, no header in the payload.
struct TriggerClient {
    std::string service;
    DataWriter* rq;
    DataReader* rr;
};
TriggerClient trigger_client(Peer& p, const std::string& service) {
    return {"/" + service, p.writer<srv::Trigger_Request_PubSubType>("rq/" + service + "Request"),
            p.reader<srv::Trigger_Response_PubSubType>("rr/" + service + "Reply", reader_qos(true, 10))};
}

bool writer_matched(DataWriter* w) {
    PublicationMatchedStatus st;
    return w->get_publication_matched_status(st) == ReturnCode_t::RETCODE_OK && st.current_count > 0;
}
bool reader_matched(DataReader* r) {
    SubscriptionMatchedStatus st;
    return r->get_subscription_matched_status(st) == ReturnCode_t::RETCODE_OK && st.current_count > 0;
}

}  // namespace

int main(int argc, char** argv) {
    Args a;
    for (int i = 1; i < argc; ++i) {
        auto val = [&](const char* opt) -> const char* {
            if (std::strcmp(argv[i], opt) != 0) return nullptr;
            if (i + 1 >= argc) { std::fprintf(stderr, "peer: %s needs a value\n", opt); std::exit(2); }
            return argv[++i];
        };
        const char* v;
        if ((v = val("--force"))) a.force = std::atof(v);
        else if ((v = val("--x"))) a.x = std::atof(v);
        else if ((v = val("--y"))) a.y = std::atof(v);
        else if ((v = val("--settle"))) a.settle = std::atof(v);
        else if ((v = val("--force-tol"))) a.force_tol = std::atof(v);
        else if ((v = val("--pos-tol"))) a.pos_tol = std::atof(v);
        else if ((v = val("--timeout"))) a.timeout = std::atof(v);
        else if ((v = val("--expect-force"))) a.expect_force = std::atof(v);
        else if ((v = val("--reset-service"))) a.reset_service = v;
        else if ((v = val("--rearm-service"))) a.rearm_service = v;
        else { std::fprintf(stderr, "peer: unknown argument %s\n", argv[i]); return 2; }
    }
    std::setvbuf(stdout, nullptr, _IOLBF, 0);  // line-buffered into the test log, also when killed
    const double expect_force = std::isnan(a.expect_force) ? a.force : a.expect_force;

    int domain = 0;
    if (const char* d = std::getenv("ROS_DOMAIN_ID")) domain = std::atoi(d);
    DomainParticipantQos pq = PARTICIPANT_QOS_DEFAULT;
    pq.name("fastdds_peer");
    Peer p;
    p.dp = DomainParticipantFactory::get_instance()->create_participant(domain, pq);
    if (!p.dp) { std::fprintf(stderr, "peer: cannot create participant\n"); return 1; }
    p.pub = p.dp->create_publisher(PUBLISHER_QOS_DEFAULT);
    p.sub = p.dp->create_subscriber(SUBSCRIBER_QOS_DEFAULT);

    // sensor streams best-effort (match the sim's reliable writers, never slow them down)
    DataReader* js_r = p.reader<sen::JointState_PubSubType>("rt/joint_states", reader_qos(false, 200));
    DataReader* w_r = p.reader<geo::WrenchStamped_PubSubType>("rt/wrench", reader_qos(false, 200));
    DataReader* st_r = p.reader<hs::ControllerState_PubSubType>("rt/hybrid_smc/state", reader_qos(true, 10));
    DataWriter* f_w = p.writer<stdm::Float64_PubSubType>("rt/hybrid_smc/force_setpoint");
    DataWriter* p_w = p.writer<geo::PointStamped_PubSubType>("rt/hybrid_smc/position_setpoint");
    TriggerClient reset = trigger_client(p, a.reset_service);
    TriggerClient rearm = trigger_client(p, a.rearm_service);

    const double t_end = wall() + a.timeout;
    sen::JointState_ js;
    geo::WrenchStamped_ wr;
    hs::ControllerState_ st;
    bool have_js = false, have_w = false, have_st = false;
    std::vector<sen::JointState_> js_log;  // joint states since the last pump call (reset check)
    auto pump = [&]() {
        SampleInfo info;
        sen::JointState_ j;
        while (js_r->take_next_sample(&j, &info) == ReturnCode_t::RETCODE_OK)
            if (info.valid_data) { js = j; have_js = true; js_log.push_back(j); }
        geo::WrenchStamped_ w;
        while (w_r->take_next_sample(&w, &info) == ReturnCode_t::RETCODE_OK)
            if (info.valid_data) { wr = w; have_w = true; }
        hs::ControllerState_ s;
        while (st_r->take_next_sample(&s, &info) == ReturnCode_t::RETCODE_OK)
            if (info.valid_data) { st = s; have_st = true; }
    };
    auto cleanup = [&]() {
        p.dp->delete_contained_entities();
        DomainParticipantFactory::get_instance()->delete_participant(p.dp);
    };
    auto fail = [&](int rc) { cleanup(); return rc; };

    std::printf("peer: waiting for /joint_states, /wrench, /hybrid_smc/state ...\n");
    std::fflush(stdout);
    while (!(have_js && have_w && have_st)) {
        if (wall() > t_end) {
            std::fprintf(stderr, "peer: TIMEOUT, got joint_states %d wrench %d state %d\n", have_js, have_w, have_st);
            return fail(2);
        }
        pump();
        js_log.clear();
        sleep_ms(5);
    }
    std::string names;
    for (auto& n : js.name()) names += (names.empty() ? "" : ",") + n;
    std::printf("peer: joint names [%s]; state phase %s\n", names.c_str(), st.phase_name().c_str());
    if (names != "base_yaw,shoulder,elbow,wrist_pitch") {
        std::fprintf(stderr, "peer: FAIL unexpected joint names [%s]\n", names.c_str());
        return fail(1);
    }
    // the setpoint writers must be matched before the first sample (volatile: a sample
    // written before matching is lost), plus the margin ros_peer.py uses
    const double match_end = std::min(t_end, wall() + 15.0);
    while (!(writer_matched(f_w) && writer_matched(p_w) && writer_matched(reset.rq) && reader_matched(reset.rr) &&
             writer_matched(rearm.rq) && reader_matched(rearm.rr))) {
        if (wall() > match_end) {
            std::fprintf(stderr,
                         "peer: TIMEOUT matching: force %d position %d reset-request %d reset-reply %d rearm-request %d rearm-reply %d\n",
                         writer_matched(f_w), writer_matched(p_w), writer_matched(reset.rq), reader_matched(reset.rr),
                         writer_matched(rearm.rq), reader_matched(rearm.rr));
            return fail(2);
        }
        sleep_ms(10);
    }
    sleep_ms(500);

    pump();
    js_log.clear();
    stdm::Float64_ f;
    f.data(a.force);
    geo::PointStamped_ ps;
    ps.header().frame_id("world");
    ps.point().x(a.x);
    ps.point().y(a.y);
    ps.point().z(0.0);
    if (!f_w->write(&f) || !p_w->write(&ps)) {
        std::fprintf(stderr, "peer: FAIL write of a setpoint refused\n");
        return fail(1);
    }
    std::printf("peer: setpoints force %.3f N, position (%.3f, %.3f) at sim t = %.3f\n", a.force, a.x, a.y,
                stamp(st.header().stamp()));
    // λ and the tool position of /hybrid_smc/state within the tolerances for 0.5 s of sim
    // time, within `settle` s (sim time and wall clock) of sim time t_sp; then |f| on /wrench
    auto converge = [&](const char* what, double t_sp) -> int {
        const double wall_sp = wall();
        double ok_since = -1.0;
        for (;;) {
            if (wall() > t_end) {
                std::fprintf(stderr, "peer: TIMEOUT waiting for convergence (%s)\n", what);
                return 2;
            }
            pump();
            js_log.clear();
            const double t = stamp(st.header().stamp());
            const double fe = std::fabs(st.force() - expect_force);
            const double pe = std::hypot(st.tool_position().x() - a.x, st.tool_position().y() - a.y);
            const bool good = fe < a.force_tol && pe < a.pos_tol && st.force_setpoint() == expect_force;
            if (good && ok_since < 0) ok_since = t;
            if (!good) ok_since = -1.0;
            if (ok_since >= 0 && t - ok_since > 0.5) break;
            if (t - t_sp > a.settle && wall() - wall_sp > a.settle) {
                std::fprintf(stderr,
                             "peer: FAIL not converged %s after %.1f s: |λ-λd| = %.3f N (λ %.3f, λd %.3f, expected %.3f), |p-pd| = %.2e m, phase %s\n",
                             what, a.settle, fe, st.force(), st.force_setpoint(), expect_force, pe, st.phase_name().c_str());
                return 1;
            }
            sleep_ms(5);
        }
        const auto& fw = wr.wrench().force();
        const double fmag = std::sqrt(fw.x() * fw.x() + fw.y() * fw.y() + fw.z() * fw.z());
        std::printf("peer: converged %s at sim t = %.3f s after t = %.3f: λ = %.3f N, |f_wrench| = %.3f N, tool = (%.4f, %.4f), phase %s\n",
                    what, ok_since - t_sp, t_sp, st.force(), fmag, st.tool_position().x(), st.tool_position().y(),
                    st.phase_name().c_str());
        if (std::fabs(fmag - expect_force) > 2 * a.force_tol) {
            std::fprintf(stderr, "peer: FAIL /wrench magnitude %.3f N far from λd %.3f\n", fmag, expect_force);
            return 1;
        }
        return 0;
    };
    if (int rc = converge("after the setpoints", stamp(st.header().stamp()))) return fail(rc);
    const std::vector<double> q_conv = js.position();
    const double t_conv = stamp(js.header().stamp());
    std::printf("peer: q_converged=%s\n", join(q_conv).c_str());

    // ---- service call: /constrained_arm_sim/reset (std_srvs/srv/Trigger) ----
    // rmw_fastrtps' client puts its reply reader's GUID into the request's related sample
    // identity and keeps the write's sample identity (writer GUID, sequence number) as the
    // request id; the server answers with related_sample_identity = that id
    // (ros2-client ServiceMapping::Enhanced: it takes the inline-QoS related identity and
    // patches the unknown sequence number with the request's own).
    auto call_trigger = [&](TriggerClient& c, srv::Trigger_Response_& out) -> int {
        const std::string& service = c.service;
        srv::Trigger_Request_ req;
        WriteParams wp;
        wp.related_sample_identity().writer_guid(c.rr->guid());
        if (!c.rq->write(&req, wp)) {
            std::fprintf(stderr, "peer: FAIL write of the %s request refused\n", service.c_str());
            return 1;
        }
        const int64_t seq = seq64(wp.sample_identity().sequence_number());
        const double deadline = wall() + 5.0;
        while (wall() < deadline) {
            srv::Trigger_Response_ resp;
            SampleInfo info;
            while (c.rr->take_next_sample(&resp, &info) == ReturnCode_t::RETCODE_OK) {
                if (!info.valid_data) continue;
                const auto& rel = info.related_sample_identity;
                const bool ours = seq64(rel.sequence_number()) == seq &&
                                  (rel.writer_guid() == c.rr->guid() || rel.writer_guid() == c.rq->guid());
                if (!ours) {
                    std::printf("peer: reply not for us (seq %lld, want %lld), ignored\n",
                                (long long)seq64(rel.sequence_number()), (long long)seq);
                    continue;
                }
                out = resp;
                std::printf("peer: %s replied to request seq %lld (related identity: %s GUID): success=%s message='%s'\n",
                            service.c_str(), (long long)seq, rel.writer_guid() == c.rr->guid() ? "reply reader" : "request writer",
                            resp.success() ? "true" : "false", resp.message().c_str());
                return 0;
            }
            sleep_ms(2);
        }
        std::fprintf(stderr, "peer: TIMEOUT no reply from %s to request seq %lld\n", service.c_str(), (long long)seq);
        return 2;
    };

    pump();
    js_log.clear();
    srv::Trigger_Response_ resp;
    if (int rc = call_trigger(reset, resp)) return fail(rc);
    if (!resp.success()) {
        std::fprintf(stderr, "peer: FAIL reset answered success=false\n");
        return fail(1);
    }
    // the joint states restart at sim time ~0 (the first one after a reset is published
    // at t = control_period with preload, 0 without); take the earliest seen
    bool restarted = false;
    sen::JointState_ first;
    double t_first = 1e9, seen_restart_at = 0;
    const double reset_deadline = wall() + 5.0;
    while (wall() < reset_deadline && !(restarted && wall() - seen_restart_at > 0.2)) {
        pump();
        for (auto& j : js_log) {
            const double t = stamp(j.header().stamp());
            if (t < 0.05 && t < t_conv - 0.5 && t < t_first) {
                if (!restarted) seen_restart_at = wall();
                restarted = true;
                t_first = t;
                first = j;
            }
        }
        js_log.clear();
        sleep_ms(2);
    }
    if (!restarted) {
        std::fprintf(stderr, "peer: FAIL no joint state near sim t = 0 within 5 s of the reset (last t = %.3f)\n",
                     stamp(js.header().stamp()));
        return fail(1);
    }
    const std::vector<double>& q0 = first.position();
    double dq = 0;
    for (size_t i = 0; i < q0.size() && i < q_conv.size(); ++i) dq = std::max(dq, std::fabs(q0[i] - q_conv[i]));
    std::printf("peer: q_start=%s (sim t = %.4f), max |q_start - q_converged| = %.4f rad\n", join(q0).c_str(), t_first, dq);
    if (q0.size() != 4 || dq < 0.01) {
        std::fprintf(stderr, "peer: FAIL the joints did not move back after the reset (max |dq| = %.4f rad)\n", dq);
        return fail(1);
    }

    // ---- service call: /hybrid_smc_controller/rearm (std_srvs/srv/Trigger) ----
    // The reset makes the joint-state stamps jump back to 0: the controller rejects them,
    // its watchdog latches joint_states_stale (hold), then it accepts the new time base.
    // A re-arm with that fresh data must succeed and the loop converge again from the
    // start pose to the same setpoints.
    pump();
    js_log.clear();
    std::printf("peer: controller phase after the reset: %s\n", st.phase_name().c_str());
    if (int rc = call_trigger(rearm, resp)) return fail(rc);
    if (!resp.success()) {
        std::fprintf(stderr, "peer: FAIL re-arm answered success=false: %s\n", resp.message().c_str());
        return fail(1);
    }
    // first state of the new time base that is no longer faulted
    const double rearm_deadline = wall() + 5.0;
    for (;;) {
        pump();
        js_log.clear();
        const double t = stamp(st.header().stamp());
        if (t < t_conv && st.phase_name().rfind("faulted", 0) != 0) break;
        if (wall() > rearm_deadline) {
            std::fprintf(stderr, "peer: FAIL still '%s' (sim t = %.3f) 5 s after a successful re-arm\n", st.phase_name().c_str(), t);
            return fail(1);
        }
        sleep_ms(5);
    }
    if (int rc = converge("after reset + re-arm", stamp(st.header().stamp()))) return fail(rc);

    std::printf("peer: PASS\n");
    std::fflush(stdout);
    cleanup();
    return 0;
}
