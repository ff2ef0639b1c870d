"""capermoma_bt.robot"""
