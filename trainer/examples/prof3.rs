use candle_core::{Device, Tensor};
use ctool_trainer::{
    adam::Adam,
    net::{self, ActorCritic},
    rng::Rng,
};
use std::time::Instant;
fn main() {
    let dev = Device::Cpu;
    let mut rng = Rng::new(0, 0);
    let (obs, act) = (97usize, 35usize);
    let net = ActorCritic::new(obs, act, &[256, 256], false, &mut rng, &dev).unwrap();
    let mut opt = Adam::new(net.named_vars(), 1e-4, 1e-5).unwrap();
    let b = 256;
    let x = Tensor::randn(0f32, 1.0, (b, obs), &dev).unwrap();
    let bias = net::mask_bias(&vec![true; b * act], act, &dev).unwrap();
    let acts = Tensor::from_vec(vec![1u32; b], b, &dev).unwrap();
    let n = 30;
    let (mut tf, mut tb, mut ta) = (0.0, 0.0, 0.0);
    for _ in 0..n {
        let t0 = Instant::now();
        let f = net.forward(&x, &bias).unwrap();
        let lp = f.logp.gather(&acts.unsqueeze(1).unwrap(), 1).unwrap().squeeze(1).unwrap();
        let loss = (lp.mean_all().unwrap().neg().unwrap() + f.value.sqr().unwrap().mean_all().unwrap()).unwrap();
        let _ = loss.to_scalar::<f32>();
        let t1 = Instant::now();
        let g = loss.backward().unwrap();
        let t2 = Instant::now();
        opt.step(&g, Some(0.5)).unwrap();
        let t3 = Instant::now();
        tf += (t1 - t0).as_secs_f64();
        tb += (t2 - t1).as_secs_f64();
        ta += (t3 - t2).as_secs_f64();
    }
    println!(
        "fwd {:.2} ms  bwd {:.2} ms  adam {:.2} ms",
        tf * 1e3 / n as f64,
        tb * 1e3 / n as f64,
        ta * 1e3 / n as f64
    );
    let a = Tensor::randn(0f32, 1.0, (256, 256), &dev).unwrap();
    let t0 = Instant::now();
    for _ in 0..100 {
        let _ = x.matmul(&Tensor::randn(0f32, 1.0, (97, 256), &dev).unwrap()).unwrap().matmul(&a).unwrap();
    }
    println!("2 matmuls 256x97x256 + 256x256x256: {:.3} ms", t0.elapsed().as_secs_f64() * 10.0);
}
