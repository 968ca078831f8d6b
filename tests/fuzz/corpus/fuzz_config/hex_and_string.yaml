version: "1"
drone: {body: {mass_kg: 0x10}}
