"""capermoma_bt.framework"""
