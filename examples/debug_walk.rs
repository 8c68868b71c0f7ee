use strider::gait::WalkPlan;
use strider::skeleton::Side;
fn main() {
    let scene = strider::scene::builtin();
    let anim = strider::motion::Animator::new(&scene).unwrap();
    let plan: &WalkPlan = anim.plan().unwrap();
    let p = plan.params();
    println!("{:?}", p);
    let sk = &scene.skeleton;
    let mut pose = sk.rest_pose();
    let mut world = strider::skeleton::WorldPose::default();
    let leg = sk.leg(Side::Left).unwrap();
    for i in 0..=24 {
        let t = i as f64 * p.t_cycle / 24.0;
        let pel = plan.pelvis(t);
        let foot = plan.foot(Side::Left, t);
        let mut sol = strider::ik::LimbSolution::default();
        plan.solve_leg(Side::Left, &pel, &foot, &mut sol);
        anim.world_at(sk, t, &mut pose, &mut world);
        let heel = sk.site_world(leg.heel, &world);
        let toe = sk.site_world(leg.toe, &world);
        println!("t={:.3} pel.y={:.4} z={:.3} foot {:?} ankle_t=({:.3},{:.3},{:.3}) ankle=({:.3},{:.3},{:.3}) reached={} miss={:.4} flex={:.1} heel.y={:.4} toe.y={:.4}",
            t, pel.position.y, pel.position.z, foot.contact, foot.ankle.x, foot.ankle.y, foot.ankle.z,
            world.pos[leg.ankle].x, world.pos[leg.ankle].y, world.pos[leg.ankle].z, sol.reached, sol.miss, sol.flexion.to_degrees(), heel.y, toe.y);
    }
}
