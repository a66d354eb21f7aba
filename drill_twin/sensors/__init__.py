"""Surface sensor model (no ROS): sample rate, latency, Gaussian noise, quantisation, seed.

    from drill_twin.sensors import ChannelSpec, SensorModel
    bank = SensorModel(table_speed=ChannelSpec(sample_rate_hz=50.0, noise_std=0.05)).bind(0.01)
    delivered = bank.observe(k, table_speed_rad_s, surface_torque_nm)   # once per period k
    speed, torque = bank.feedback                                       # what a controller reads
"""

from drill_twin.sensors.model import (CHANNELS, ChannelSpec, Measurement, SensedChannel,
                                      SensedRecord, SensorBank, SensorError, SensorLog,
                                      SensorModel, quantise)

__all__ = ["CHANNELS", "ChannelSpec", "Measurement", "SensedChannel", "SensedRecord",
           "SensorBank", "SensorError", "SensorLog", "SensorModel", "quantise"]
