//! The controller under test: sensor volts in, valve volts out.

use hydrohil_config::Experiment;
use hydrohil_model::Outputs;
use hydrohil_rt::{AnalogChannel, ChannelError, Converter, Direction, IoConfig, resolve_channels};
use hydrohil_sim::Controllers;

use crate::plant::{HilCommand, INPUT_NAMES, OUTPUT_NAMES};

/// Why the controller cannot work with a channel map.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ControllerError {
    /// The channel map is invalid.
    #[error("[io] channel map: {0}")]
    Channel(#[from] ChannelError),
    /// An axis under control has no sensor channel for its position.
    #[error(
        "axis.{axis} has a controller but [io] outputs has no channel for \"{axis}\"; add {{ signal = \"{axis}\", range = [...] }} to io.outputs"
    )]
    NoSensor {
        /// The axis / signal.
        axis: &'static str,
    },
    /// An axis under control has no command channel for its valve.
    #[error(
        "axis.{axis} has a controller but [io] inputs has no channel for \"{valve}\"; add {{ signal = \"{valve}\", range = [-1.0, 1.0] }} to io.inputs"
    )]
    NoCommand {
        /// The axis.
        axis: &'static str,
        /// The valve command signal.
        valve: &'static str,
    },
}

const AXES: [&str; 3] = ["theta1", "theta2", "xp"];

/// The scenario's PD controllers behind the board's channel map: the stand-in for the
/// paper's op-amp PD boards. Each [`PdController::update`] converts the sensor volts back
/// to signals (with the same quantised map as the target's DAC), runs the PD controllers
/// against the references at the frame's simulation time and converts the valve commands
/// to volts. Allocation-free after construction.
#[derive(Debug, Clone)]
pub struct PdController {
    ctl: Controllers,
    sensors: Vec<AnalogChannel>,
    commands: Vec<AnalogChannel>,
    held: [f64; 6],
    pos_ch: [Option<usize>; 3],
    meas: Outputs,
    u: [f64; 3],
    refs: [f64; 3],
}

impl PdController {
    /// Applies a run-time command between two updates (gains, a reference move starting
    /// at the last frame's time, reset, loads on load channels). Allocation-free; `false`
    /// if it does not apply (an axis without a controller).
    pub fn apply(&mut self, c: HilCommand) -> bool {
        match c {
            HilCommand::SetGains { axis, gains } => match self.ctl.pd_mut(usize::from(axis)) {
                Some(pd) => {
                    pd.gains = gains;
                    true
                }
                None => false,
            },
            HilCommand::SetReference {
                axis,
                target,
                duration,
            } => self
                .ctl
                .set_move(usize::from(axis), target, duration, self.meas.t),
            HilCommand::SetLoads(l) => {
                self.held[3..6].copy_from_slice(&l);
                true
            }
            HilCommand::Reset => {
                self.ctl.reset();
                true
            }
            HilCommand::SetParams(_) => true,
            HilCommand::InsertFault | HilCommand::RemoveFault { .. } => false,
        }
    }
}

impl PdController {
    /// The controllers of `exp` behind the channel map of `io`.
    pub fn new(exp: &Experiment, io: &IoConfig) -> Result<PdController, ControllerError> {
        let conv = Converter::new(io.bits, io.volts[0], io.volts[1])?;
        let sensors = resolve_channels(&io.outputs, &OUTPUT_NAMES, conv, Direction::Output)?;
        let commands = resolve_channels(&io.inputs, &INPUT_NAMES, conv, Direction::Input)?;
        let specs = exp.scenario.axis.as_array();
        let mut pos_ch = [None; 3];
        for a in 0..3 {
            pos_ch[a] = sensors.iter().position(|c| c.signal == AXES[a]);
            if specs[a].is_some() {
                if pos_ch[a].is_none() {
                    return Err(ControllerError::NoSensor { axis: AXES[a] });
                }
                if !commands.iter().any(|c| c.index == a) {
                    return Err(ControllerError::NoCommand {
                        axis: AXES[a],
                        valve: INPUT_NAMES[a],
                    });
                }
            }
        }
        let s = &exp.scenario;
        let l = s.loads;
        Ok(PdController {
            ctl: Controllers::from_scenario(s, &exp.plant, s.solver.step),
            sensors,
            commands,
            held: [0.0, 0.0, 0.0, l.tau_ext1, l.tau_ext2, l.f_ext],
            pos_ch,
            meas: Outputs::default(),
            u: [0.0; 3],
            refs: [f64::NAN; 3],
        })
    }

    /// Sensor channels a frame carries.
    pub fn sensor_channels(&self) -> usize {
        self.sensors.len()
    }

    /// Command channels a frame carries.
    pub fn command_channels(&self) -> usize {
        self.commands.len()
    }

    /// One sample at simulation time `t`: sensor volts in, command volts out. Command
    /// channels of load inputs carry the scenario's constant loads.
    pub fn update(&mut self, t: f64, sensor_volts: &[f32], command_volts: &mut [f32]) {
        for a in 0..3 {
            if let Some(i) = self.pos_ch[a] {
                self.meas.pos[a] = self.sensors[i].to_value(sensor_volts[i]);
            }
        }
        self.meas.t = t;
        let (u, r) = self.ctl.update(t, &self.meas);
        self.u = u;
        self.refs = r;
        for (ch, v) in self.commands.iter().zip(command_volts.iter_mut()) {
            let value = if ch.index < 3 {
                u[ch.index]
            } else {
                self.held[ch.index]
            };
            *v = ch.to_volts(value);
        }
    }

    /// The valve commands of the last update (before the DAC).
    pub fn commands(&self) -> [f64; 3] {
        self.u
    }

    /// The references of the last update (NaN on axes without one).
    pub fn references(&self) -> [f64; 3] {
        self.refs
    }

    /// The measured positions of the last update (after the ADC).
    pub fn positions(&self) -> [f64; 3] {
        self.meas.pos
    }
}

/// The PD controller stepped inside the target's loop, on the controller end of the
/// loopback board (`hydrohil serve` with `io.backend = "loopback"`).
///
/// [`InLoopPd::exchange`] runs once per period on the loop's thread, right after the
/// sensor frame of step k has been sent: it reads that frame, updates the PD controllers
/// and sends the command frame, which the loop applies at step k + 1. That is the lockstep
/// timing (the command computed from the state at t is applied over [t, t + h]), with no
/// transport delay beyond the sample and no thread that could fall behind the loop under
/// load: the run's numbers depend only on the model, the scenario and the converters.
/// Allocation-free after construction.
pub struct InLoopPd {
    ctl: PdController,
    link: hydrohil_rt::LoopbackPeer,
    sensor: Vec<f32>,
    cmd: Vec<f32>,
    commands: Option<rtrb::Consumer<HilCommand>>,
    replies: u64,
}

impl InLoopPd {
    /// `ctl` on the controller end `link` of a loopback board.
    pub fn new(ctl: PdController, link: hydrohil_rt::LoopbackPeer) -> Self {
        Self {
            sensor: vec![0.0; ctl.sensor_channels()],
            cmd: vec![0.0; ctl.command_channels()],
            ctl,
            link,
            commands: None,
            replies: 0,
        }
    }

    /// Run-time commands for the controller ([`PdController::apply`]), drained before each
    /// update.
    pub fn with_commands(mut self, commands: rtrb::Consumer<HilCommand>) -> Self {
        self.commands = Some(commands);
        self
    }

    /// One exchange: apply pending commands, answer the newest sensor frame (if any).
    pub fn exchange(&mut self) {
        use hydrohil_rt::ControllerLink;
        if let Some(rx) = self.commands.as_mut() {
            while let Ok(c) = rx.pop() {
                self.ctl.apply(c);
            }
        }
        let mut newest = None;
        while let Some(h) = self.link.recv_sensor(&mut self.sensor) {
            newest = Some(h);
        }
        if let Some(h) = newest {
            self.ctl.update(h.sim_time, &self.sensor, &mut self.cmd);
            if self.link.send_command(h.seq, h.sim_time, &self.cmd) {
                self.replies += 1;
            }
        }
    }

    /// Command frames sent so far.
    pub fn replies(&self) -> u64 {
        self.replies
    }

    /// The controller.
    pub fn controller(&self) -> &PdController {
        &self.ctl
    }

    /// Installs it as the executive's in-loop controller
    /// ([`hydrohil_rt::Executive::set_in_loop_controller`]).
    pub fn install<P, B, C>(mut self, ex: &mut hydrohil_rt::Executive<P, B, C>)
    where
        P: hydrohil_rt::Plant,
        B: hydrohil_rt::IoBoard,
        C: hydrohil_rt::Clock,
    {
        ex.set_in_loop_controller(move || self.exchange());
    }
}
