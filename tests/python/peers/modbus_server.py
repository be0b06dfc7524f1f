"""An FT 300's Modbus registers served by pymodbus on a serial port (a
pty): the independent device-side peer of forcectl's FT 300 driver.
Usage: modbus_server.py PORT. Prints "ready" once it serves."""

import asyncio
import sys

from pymodbus import FramerType
from pymodbus.datastore import ModbusDeviceContext, ModbusSequentialDataBlock, ModbusServerContext
from pymodbus.server import StartAsyncSerialServer

regs = [0] * 600
# 180..185: Fx Fy Fz (N x 100), Mx My Mz (N·m x 1000), two's complement
for i, v in enumerate([150, -200, 1025, 100, -200, 30]):
    regs[180 + i] = v & 0xFFFF
# 500..502: firmware "FTS300"
for i, pair in enumerate([b"FT", b"S3", b"00"]):
    regs[500 + i] = int.from_bytes(pair, "big")
regs[514] = 2026


async def main(port):
    # pymodbus adds 1 to the request's address in a device context
    hr = ModbusSequentialDataBlock(1, regs)
    ctx = ModbusServerContext(devices={9: ModbusDeviceContext(hr=hr)}, single=False)
    task = asyncio.create_task(
        StartAsyncSerialServer(context=ctx, port=port, baudrate=19200, framer=FramerType.RTU)
    )
    await asyncio.sleep(0.3)
    print("ready", flush=True)
    await task


asyncio.run(main(sys.argv[1]))
