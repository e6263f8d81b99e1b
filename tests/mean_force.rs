//! The fluid-mediated mean force between two HDPE grains at rest in the seed's ethanol, and
//! what the correction leaves of it (a reduced version of docs/validation.md's measurement).

use dpdem::sedimentation::calibration::{self, Fluid, HeldGrain, MeanForceSetup};
use dpdem::sedimentation::{presets, Plan};

#[test]
fn the_correction_cancels_the_depletion_attraction() {
    let mut scenario = presets::preset("default").unwrap();
    scenario.mean_force.correct = false; // only the fluid and a_SL are needed here
    let plan = Plan::new(&scenario).unwrap();
    let grain = HeldGrain { radius: 1.2, repulsion: plan.solids[1].repulsion };
    let setup = MeanForceSetup {
        fluid: Fluid::from(&plan.fluid),
        grains: [grain, grain],
        equilibrate_time: 2.0,
        sample_time: 5.0,
        seed: 11,
    };
    let (gaps, range) = calibration::gaps(1.2, 1.2, 0.3).unwrap();
    let measured = calibration::measure(&setup, &gaps, None).unwrap();
    // Without the correction the grains attract strongly at contact: about 85 (docs/physics.md),
    // hundreds of times the buoyant weight of such a grain under the default preset's gravity.
    let contact = measured[0];
    assert!(contact.force < -60.0, "mean force at contact {contact:?}");
    let weight = (plan.solids[1].mass_density - 3.0) * 4.0 / 3.0 * std::f64::consts::PI * 1.2f64.powi(3) * plan.gravity;
    assert!(-contact.force > 200.0 * weight, "{} vs weight {weight}", contact.force);

    // With the measured table cancelled, another seed finds no systematic force left.
    let table = calibration::table(&measured, range, (1.2, 1.2)).unwrap();
    let check = MeanForceSetup { seed: 97, sample_time: 15.0, ..setup };
    let residual = calibration::measure(&check, &[0.05, 0.45], Some(&table)).unwrap();
    println!("contact {contact:?}; weight {weight:.4}; residual with the correction {residual:?}");
    for p in &residual {
        // Each table node carries its own sampling error (about 1-2 here) on top of the check's.
        assert!(p.force.abs() < 6.0 + 3.0 * p.error, "residual at gap {}: {} ± {}", p.gap, p.force, p.error);
    }
}
