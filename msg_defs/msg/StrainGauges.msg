# One set of raw strain-gauge readings from the Lord 15-50 F/T sensor
# (Volpe & Khosla 1993, sec. 5.5 and Figs 5-6): 8 gauges per set, one set per
# 2.4 ms at the paper's 416 Hz, each set delivered as 8 clumped transfers.
# Published on /ft_sensor/gauges by force_sensor_driver, one message per set.

uint8 FLAG_OVERLOAD = 1       # at least one gauge at ADC saturation
uint8 FLAG_SEQUENCE_GAP = 2   # one or more sets missing before this one
uint8 FLAG_DUPLICATE = 4      # same sequence number as the previous set
uint8 FLAG_INVALID_INPUT = 8  # upstream wrench was NaN/inf; gauges not meaningful

std_msgs/Header header        # stamp: acquisition time of the set's first transfer [s]; frame_id: sensor frame
uint32 sequence               # set counter, +1 per set, wraps at 2^32 [-]
int32[8] gauges               # raw ADC counts of the 8 strain gauges [count]
float32[8] transfer_offset    # arrival of each transfer after the set's first one [s]
uint8 flags                   # bitwise OR of FLAG_* above [-]
